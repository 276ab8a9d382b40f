//! The 2D form of textbook exercises (docs/conventions.md#bsp-trees): `[[segment]]`s named by the
//! file, in list order, each with its front on the left of a -> b (normal (-(b-a).y, (b-a).x)). The
//! tree is the same generic [`Tree`] the 3D scenes use, over [`glam::DVec2`]; a split segment's
//! parts keep its direction, so each part's front is still the left of its own a -> b.

use super::{BuildOrder, InputPolygon, Tree};
use crate::scene::SegmentScene;
use glam::DVec2;

/// A segment file's segments as BSP input: name and the end points [a, b].
pub fn segment_polygons(scene: &SegmentScene) -> Vec<InputPolygon<DVec2>> {
    scene
        .segments
        .iter()
        .map(|s| InputPolygon {
            name: s.name.clone(),
            vertices: vec![s.a, s.b],
        })
        .collect()
}

impl Tree<DVec2> {
    /// The tree over a segment file, named by the segments' names.
    pub fn from_segments(scene: &SegmentScene, order: BuildOrder) -> Tree<DVec2> {
        Tree::build(&segment_polygons(scene), order)
    }
}
