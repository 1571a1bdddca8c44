//! The camera: a view matrix, a perspective or parallel projection and the frame size.
//!
//! Conventions (DESIGN.md): world right-handed, +Y up; view space looks down −Z; clip-space depth
//! runs from 0 at the near plane to 1 at the far plane (glam's `*_rh` projections).

use glam::camera::rh::proj::directx as proj;
use glam::{Mat4, Vec3};

use crate::buffer::FrameSize;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The centre.
    #[must_use]
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Half the diagonal: the radius of a sphere around the box.
    #[must_use]
    pub fn radius(&self) -> f32 {
        (self.max - self.min).length() * 0.5
    }
}

/// How view space maps to clip space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective with a vertical field of view (radians).
    Perspective {
        /// Vertical field of view in radians.
        fov_y: f32,
        /// Near plane distance (> 0).
        near: f32,
        /// Far plane distance (> near).
        far: f32,
    },
    /// Parallel (orthographic) projection of a view volume `height` tall (width from the aspect).
    Parallel {
        /// Height of the view volume in world units.
        height: f32,
        /// Near plane distance.
        near: f32,
        /// Far plane distance (> near).
        far: f32,
    },
}

impl Projection {
    /// Perspective with a 45° vertical field of view; planes are set when the camera is fitted.
    #[must_use]
    pub fn perspective_default() -> Self {
        Projection::Perspective {
            fov_y: 45f32.to_radians(),
            near: 0.1,
            far: 100.0,
        }
    }

    /// Parallel projection; its extent and planes are set when the camera is fitted.
    #[must_use]
    pub fn parallel_default() -> Self {
        Projection::Parallel {
            height: 2.0,
            near: 0.1,
            far: 100.0,
        }
    }

    /// True for a parallel projection.
    #[must_use]
    pub fn is_parallel(&self) -> bool {
        matches!(self, Projection::Parallel { .. })
    }
}

/// A camera: where it is, how it projects, how many pixels it fills.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World → view transform.
    pub view: Mat4,
    /// View → clip projection.
    pub projection: Projection,
    /// The frame it renders.
    pub size: FrameSize,
}

impl Camera {
    /// A camera at `eye` looking at `target` with `up` roughly up. Degenerate inputs (eye at the
    /// target, up parallel to the view direction) are repaired: the view direction falls back to
    /// −Z and `up` to a perpendicular axis.
    #[must_use]
    pub fn look_at(
        eye: Vec3,
        target: Vec3,
        up: Vec3,
        projection: Projection,
        size: FrameSize,
    ) -> Self {
        let forward = (target - eye).normalize_or(Vec3::NEG_Z);
        let mut up = up.normalize_or(Vec3::Y);
        if forward.cross(up).length_squared() < 1e-10 {
            up = if forward.y.abs() < 0.9 {
                Vec3::Y
            } else {
                Vec3::Z
            };
        }
        let view = glam::camera::rh::view::look_to_mat4(eye, forward, up);
        Camera {
            view,
            projection,
            size,
        }
    }

    /// A camera that frames `bounds`: it looks at the centre from the front-right-above direction
    /// (−Z is forward, so the eye sits on +Z), far enough that the bounding sphere fits the field of
    /// view, with near and far planes hugging the sphere. Parallel projections get a view volume
    /// that holds the sphere.
    #[must_use]
    pub fn fit(bounds: &Aabb, projection: Projection, size: FrameSize) -> Self {
        let dir = Vec3::new(0.45, 0.35, 1.0).normalize();
        Self::fit_from(bounds, dir, projection, size)
    }

    /// Like [`Camera::fit`], with the eye on the ray from the centre along `from_dir`.
    #[must_use]
    pub fn fit_from(
        bounds: &Aabb,
        from_dir: Vec3,
        projection: Projection,
        size: FrameSize,
    ) -> Self {
        let center = bounds.center();
        let radius = bounds.radius().max(1e-3);
        let dir = from_dir.normalize_or(Vec3::Z);
        let aspect = size.aspect();
        match projection {
            Projection::Perspective { fov_y, .. } => {
                let fov_y = fov_y.clamp(1e-3, 3.1);
                // The sphere must fit the narrower of the two fields of view.
                let half_x = ((fov_y * 0.5).tan() * aspect).atan();
                let half = (fov_y * 0.5).min(half_x);
                let distance = radius / half.sin() * 1.05;
                let near = (distance - radius * 1.1).max(distance * 1e-3);
                let far = distance + radius * 1.1;
                Self::look_at(
                    center + dir * distance,
                    center,
                    Vec3::Y,
                    Projection::Perspective { fov_y, near, far },
                    size,
                )
            }
            Projection::Parallel { .. } => {
                let distance = radius * 2.0;
                let height = 2.1 * radius * if aspect < 1.0 { 1.0 / aspect } else { 1.0 };
                Self::look_at(
                    center + dir * distance,
                    center,
                    Vec3::Y,
                    Projection::Parallel {
                        height,
                        near: radius * 0.5,
                        far: distance + radius * 1.5,
                    },
                    size,
                )
            }
        }
    }

    /// The same camera rendering a different frame size.
    #[must_use]
    pub fn with_size(mut self, size: FrameSize) -> Self {
        self.size = size;
        self
    }

    /// View → clip matrix (depth 0 at near, 1 at far).
    #[must_use]
    pub fn projection_matrix(&self) -> Mat4 {
        let aspect = self.size.aspect();
        match self.projection {
            Projection::Perspective { fov_y, near, far } => {
                proj::perspective(fov_y, aspect, near, far)
            }
            Projection::Parallel { height, near, far } => {
                let h = height * 0.5;
                let w = h * aspect;
                proj::orthographic(-w, w, -h, h, near, far)
            }
        }
    }

    /// World → clip matrix.
    #[must_use]
    pub fn view_projection(&self) -> Mat4 {
        self.projection_matrix() * self.view
    }

    /// The eye position in world space.
    #[must_use]
    pub fn eye(&self) -> Vec3 {
        self.view.inverse().transform_point3(Vec3::ZERO)
    }

    /// The unit view direction in world space (the view's −Z).
    #[must_use]
    pub fn forward(&self) -> Vec3 {
        self.view
            .inverse()
            .transform_vector3(Vec3::NEG_Z)
            .normalize_or(Vec3::NEG_Z)
    }

    /// The unit vector from a world point towards the viewer: towards the eye for perspective,
    /// the reverse view direction for parallel projection.
    #[must_use]
    pub fn to_viewer(&self, point: Vec3) -> Vec3 {
        if self.projection.is_parallel() {
            -self.forward()
        } else {
            (self.eye() - point).normalize_or(-self.forward())
        }
    }

    /// True when the camera's numbers are usable (finite matrix, positive planes, near < far).
    #[must_use]
    pub fn is_valid(&self) -> bool {
        let planes_ok = match self.projection {
            Projection::Perspective { fov_y, near, far } => {
                fov_y > 0.0 && fov_y < std::f32::consts::PI && near > 0.0 && far > near
            }
            Projection::Parallel { height, near, far } => height > 0.0 && far > near,
        };
        planes_ok && self.view.is_finite() && self.view_projection().is_finite()
    }
}
