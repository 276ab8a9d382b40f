//! The f64 reference (the oracle): illumination, shading, coverage, BSP ordering, rendering.
//!
//! Depends on the shared modules only: [`crate::scene`] (the validated scene),
//! [`crate::image_io`] (images and encodings) and [`crate::tolerance`] (named constants). Never on
//! [`crate::fast`], so that a bug in the fast path cannot hide in both.

pub mod bsp;
pub mod camera;
pub mod clip;
pub mod coverage;
pub mod deviation;
pub mod illumination;
pub mod point;
pub mod render;
pub mod shading;

pub use deviation::{Deviation, Deviations};
pub use illumination::{Breakdown, LightTerms, Lighting, Model};
pub use render::{RenderOptions, render, render_painter};
