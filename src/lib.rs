//! Prism: a data-oriented CPU renderer — colour, illumination, shading and hidden-surface removal
//! from a textbook made into fast software.
//!
//! This root crate re-exports the workspace's crates and holds the frame pipeline that chains
//! their passes ([`pipeline`]), the built-in scene ([`builtin`]), the lighting `prism render`
//! gives a scene ([`lighting`]) and the `prism` command.
//!
//! ```
//! use prism::pipeline::{self, Frame, FrameConfig};
//!
//! let scene = prism::builtin::scene();
//! let camera = prism::builtin::camera(prism::FrameSize::new(64, 36).unwrap());
//! let mut frame = Frame::new(&camera);
//! let stats = pipeline::render(&scene, &camera, &FrameConfig::new(), &mut frame);
//! assert!(stats.pixels_covered > 0);
//! ```
#![forbid(unsafe_code)]

pub mod awake;
pub mod builtin;
pub mod lighting;
pub mod overlay;
pub mod pipeline;

pub use prism_color as color;
pub use prism_core::*;
pub use prism_hsr as hsr;
pub use prism_io as io;
pub use prism_shade as shade;
