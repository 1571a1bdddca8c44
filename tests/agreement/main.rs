//! The visibility contract (DESIGN.md): the mismatch classifier itself, and every hidden-surface
//! algorithm measured against the z-buffer on the shared real models and the built-in scene.

mod checker;
mod models;
