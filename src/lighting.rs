//! How `prism render` lights a scene: a light given on the command line replaces the scene's,
//! a scene that brings none gets a key light, and one without ambient light gets a little. Many
//! models (FlightHelmet among them) bring no lights and would otherwise shade black. The benches
//! light their real models the same way, so they time the frame `prism render` makes.

use glam::Vec3;
use prism_core::{Camera, Lights, Scene};

/// The ambient light a scene without any gets.
pub const DEFAULT_AMBIENT: Vec3 = Vec3::splat(0.1);

/// Replaces the lights of `scene` by one white directional light travelling along `direction`,
/// keeping its ambient light ([`DEFAULT_AMBIENT`] where it has none).
pub fn light_along(scene: &mut Scene, direction: Vec3) {
    let ambient = scene.lights.ambient;
    scene.lights = Lights {
        ambient,
        ..Lights::default()
    };
    scene.lights.push_directional(direction, Vec3::ONE);
    default_ambient(scene);
}

/// Lights `scene` as `prism render` does: along `light` when given ([`light_along`]); otherwise,
/// when the scene has no lights, a key light from over the viewer's shoulder; and
/// [`DEFAULT_AMBIENT`] where it has no ambient light.
pub fn light_scene(scene: &mut Scene, camera: &Camera, light: Option<Vec3>) {
    if let Some(direction) = light {
        light_along(scene, direction);
        return;
    }
    if scene.lights.is_empty() {
        let f = camera.forward();
        let right = f.cross(Vec3::Y).normalize_or(Vec3::X);
        scene
            .lights
            .push_directional(f - Vec3::Y * 0.9 + right * 0.7, Vec3::splat(0.9));
    }
    default_ambient(scene);
}

/// Sets the ambient light of `scene` to [`DEFAULT_AMBIENT`] where it has none.
fn default_ambient(scene: &mut Scene) {
    if scene.lights.ambient == Vec3::ZERO {
        scene.lights.ambient = DEFAULT_AMBIENT;
    }
}
