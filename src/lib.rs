//! phong-oracle: what a local-illumination renderer should have drawn.
//!
//! The crate is split by trust (see `ARCHITECTURE.md`):
//! - [`scene`]: the scene file format, OBJ/MTL loading and validation; shared by everyone.
//! - [`reference`]: the f64 oracle. Depends on `scene` only.
//! - [`fast`]: the f32 rasterizer. Never imported by `reference`.
//! - [`compare`]: image diffing, the one place where images from different renderers meet.
//! - [`grade`]: grading of student images, numeric answers and BSP orders.
//! - [`image_io`]: PNG and EXR reading and writing.
//! - [`check`]: differential testing of external renderers: generated scenes, tolerance
//!   presets, shrinking, reports.

pub mod bench;
pub mod check;
pub mod compare;
pub mod fast;
pub mod grade;
pub mod image_io;
pub mod reference;
pub mod report;
pub mod scene;
pub mod stability;
pub mod tolerance;
