//! The f64 reference (the oracle): illumination, shading, coverage, BSP ordering, rendering.
//!
//! Depends on [`crate::scene`] only; never on [`crate::fast`], so that a bug in the fast path
//! cannot hide in both.

pub mod bsp;
pub mod deviation;
pub mod illumination;
pub mod point;

pub use deviation::{Deviation, Deviations};
pub use illumination::{Breakdown, LightTerms, Lighting, Model};
