//! The scene generator as a proptest [`Strategy`], for renderer authors' own Rust tests (cargo
//! feature `proptest`).
//!
//! [`scenes`] draws generated scenes (as `phong-oracle gen` writes them, with meshes inline) and
//! shrinks a failing one with the same simplifications as `check` ([`super::shrink`]): proptest
//! keeps a step when the test still fails. Together with [`super::assert_matches_reference`],
//! whose panic message is the diagnosis, a renderer is property-tested in a few lines:
//!
//! ```
//! use phong_oracle::check::judge::Preset;
//! use phong_oracle::check::profile::Profile;
//! use phong_oracle::check::{assert_matches_reference, strategy};
//! use proptest::prelude::*;
//!
//! /// The renderer under test: here the project's own f32 rasterizer.
//! fn my_renderer(scene: &phong_oracle::scene::Scene) -> phong_oracle::image_io::Image {
//!     phong_oracle::fast::render(scene, &Default::default()).expect("renders")
//! }
//!
//! proptest! {
//!     #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]
//!     fn my_renderer_draws_what_the_oracle_says(
//!         scene in strategy::scenes(Profile::resolve("minimal").unwrap())
//!     ) {
//!         let image = my_renderer(&scene);
//!         assert_matches_reference(&scene, &image, Preset::F32);
//!     }
//! }
//! # my_renderer_draws_what_the_oracle_says();
//! ```

use super::case::Case;
use super::generate::generate;
use super::profile::Profile;
use super::shrink::candidates;
use crate::scene::{Scene, SceneFile, parse_str};
use proptest::strategy::{NewTree, Strategy, ValueTree};
use proptest::test_runner::TestRunner;
use std::path::Path;

/// Generated scenes of `profile` (meshes written inline, so nothing touches the disk).
pub fn scenes(profile: Profile) -> SceneStrategy {
    SceneStrategy { profile }
}

/// See [`scenes`].
#[derive(Debug, Clone)]
pub struct SceneStrategy {
    profile: Profile,
}

/// A case's scene as the loader reads it, or None when it does not load.
fn load(case: &Case) -> Option<Scene> {
    match parse_str(&case.to_toml("generated"), Path::new("generated.toml")).ok()? {
        SceneFile::Scene(s) => Some(*s),
        SceneFile::Segments(_) => None,
    }
}

fn inline(mut case: Case) -> Case {
    for o in &mut case.objects {
        o.mesh = false;
    }
    case
}

impl Strategy for SceneStrategy {
    type Tree = SceneTree;
    type Value = Scene;

    fn new_tree(&self, runner: &mut TestRunner) -> NewTree<Self> {
        use rand::Rng as _;
        loop {
            let seed = runner.rng().next_u64();
            let case = inline(generate(&self.profile, seed, 0).case);
            if let Some(scene) = load(&case) {
                return Ok(SceneTree {
                    base: case.clone(),
                    current: case,
                    scene,
                    cands: Vec::new(),
                    next: 0,
                    started: false,
                    pending: false,
                });
            }
        }
    }
}

/// A generated case and where its shrinking stands.
#[derive(Debug, Clone)]
pub struct SceneTree {
    /// The smallest case known to fail.
    base: Case,
    /// The case being tried.
    current: Case,
    scene: Scene,
    cands: Vec<Case>,
    next: usize,
    started: bool,
    /// Whether `current` is a trial not yet known to fail.
    pending: bool,
}

impl ValueTree for SceneTree {
    type Value = Scene;

    fn current(&self) -> Scene {
        self.scene.clone()
    }

    fn simplify(&mut self) -> bool {
        // A second simplify without complicate: the last trial still failed, so it is the new
        // base, and its own simplifications come next.
        if self.pending || !self.started {
            self.base = self.current.clone();
            self.cands = candidates(&self.base);
            self.next = 0;
            self.started = true;
        }
        while self.next < self.cands.len() {
            let c = self.cands[self.next].clone();
            self.next += 1;
            if let Some(s) = load(&c) {
                self.current = c;
                self.scene = s;
                self.pending = true;
                return true;
            }
        }
        self.pending = false;
        false
    }

    fn complicate(&mut self) -> bool {
        if !self.pending {
            return false;
        }
        // The trial passed: back to the base, and the next simplification.
        self.current = self.base.clone();
        self.scene = load(&self.current).expect("the base case loaded before");
        self.pending = false;
        self.next < self.cands.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::test_runner::{Config, TestError};

    /// proptest's own shrinking, driven by the case simplifications, brings a "bug" that needs
    /// only one lit triangle down to one triangle and one light.
    #[test]
    fn proptest_shrinks_a_failing_scene_with_the_case_simplifications() {
        let mut runner = TestRunner::new(Config {
            cases: 16,
            max_shrink_iters: 10_000,
            ..Config::default()
        });
        let r = runner.run(&scenes(Profile::resolve("standard").unwrap()), |s| {
            if !s.lights.is_empty() && !s.triangles.is_empty() {
                Err(proptest::test_runner::TestCaseError::fail("a lit triangle"))
            } else {
                Ok(())
            }
        });
        match r {
            Err(TestError::Fail(_, s)) => {
                assert_eq!(s.triangles.len(), 1);
                assert_eq!(s.lights.len(), 1);
                assert_eq!(s.render.samples_per_pixel, 1);
            }
            other => panic!("expected a shrunk failure, got {other:?}"),
        }
    }
}
