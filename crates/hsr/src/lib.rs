//! `prism-hsr`: hidden-surface removal. Every algorithm here fills the same
//! [`prism_core::VisibilityBuffer`] from the same [`prism_core::ScreenTriangles`] and selection of
//! rows, through the shared triangle setup of `prism_core::raster`, so they are interchangeable
//! and can be checked against each other (DESIGN.md, "The visibility contract").
//!
//! ```
//! use prism_core::{procedural, Camera, FrameSize, Projection, SceneBuilder, geometry};
//! use glam::Vec3;
//!
//! let mut b = SceneBuilder::new();
//! let m = b.material_diffuse(Vec3::ONE);
//! b.add_mesh(&procedural::uv_sphere(Vec3::ZERO, 1.0, 8, 16), m, false);
//! let scene = b.build().unwrap();
//! let camera = Camera::fit(&scene.bounds().unwrap(), Projection::perspective_default(), FrameSize::new(32, 32).unwrap());
//! let screen = geometry::transform(&scene, &camera);
//! let all: Vec<u32> = (0..screen.len() as u32).collect();
//! let vis = prism_hsr::zbuffer::render(&screen, &all);
//! assert!(vis.covered() > 0);
//! ```
#![forbid(unsafe_code)]

pub mod agreement;
pub mod backface;
pub mod painter;
pub mod raycast;
pub mod warnock;
pub mod zbuffer;
