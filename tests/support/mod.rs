//! Test support shared by several integration tests.
pub mod dd;
