//! The fixture class `fixtures/class/`: an assignment and ten student folders, generated from the
//! reference with deliberate mistakes. Regenerate (only on purpose) with
//! `cargo test --test grade_batch -- --ignored generate_class`; the test
//! `class_fixture_matches_its_generator` checks the committed files still equal this output.

use super::{edge_shift, uniform_noise};
use phong_oracle::grade::diagnosis::{Codes, SceneRenders};
use phong_oracle::grade::html::codes_png;
use phong_oracle::reference::render::{RenderOptions, render};
use phong_oracle::reference::{Deviation, Deviations};
use phong_oracle::scene::load_scene;
use std::path::Path;

pub const ASSIGNMENT: &str = r#"# Fixture class: the assignment of `fixtures/class/submissions/` (generated, see
# tests/grade_support/class.rs). Grade it with
#   phong-oracle grade batch fixtures/class/assignment.toml fixtures/class/submissions --out OUT
name = "Fixture class: local illumination"

[[task]]
name = "sphere"
kind = "image"
scene = "scenes/sphere_floor.toml"
file = "sphere.png"
points = 10

[[task]]
name = "cube"
kind = "image"
scene = "scenes/cube_blinn.toml"
file = "cube.png"
points = 6
edge_tolerance = 1

[[task]]
name = "tutorial"
kind = "numbers"
scene = "../scenes/tutorial7.toml"
point = [0.333, 1, 1]
file = "answers.toml"
points = 4

[[task]]
name = "bsp"
kind = "bsp"
scene = "../scenes/bsp_exercise.toml"
eye = [8, 6]
file = "bsp.txt"
points = 2
"#;

/// Orders for the bsp task (eye (8, 6); derived by hand in fixtures/scenes/bsp_exercise.toml).
pub const BSP_CORRECT: &str = "1 3b 4b 5b 0 2 5ff 3f 4f 5fb\n";
/// Front to back.
pub const BSP_REVERSED: &str = "5fb 4f 3f 5ff 2 0 5b 4b 3b 1\n";
/// A valid painter's order, not the tree's (3f and 5ff do not overlap from the eye).
pub const BSP_PAINTER: &str = "1 3b 4b 5b 0 2 3f 5ff 4f 5fb\n";
/// Unsplit names.
pub const BSP_UNSPLIT: &str = "1 3 4 5 0 2\n";

pub const CORRECT_ANSWERS: &str =
    "ambient = 0.07\ndiffuse = 0.444\nspecular = 0.128\ntotal = 0.642\n";
/// The tutorial's printed answers (its L.V slip).
pub const PRINTED_ANSWERS: &str =
    "ambient = 0.07\ndiffuse = 0.444\nspecular = 0.224\ntotal = 0.738\n";

/// What each student handed in: (folder, sphere, cube, answers). A sphere or cube entry is a
/// deviation set, or one of the special submissions.
pub enum Sub {
    Render(Deviations),
    Noisy(Deviations),
    EdgeShifted,
    Missing,
    WrongSize,
    Corrupt,
}

pub fn students() -> Vec<(&'static str, Sub, Sub, Option<&'static str>)> {
    use Deviation::*;
    let d = |x: Deviation| Sub::Render(x.into());
    let ok = || Sub::Render(Deviations::NONE);
    vec![
        ("alice", ok(), ok(), Some(CORRECT_ANSWERS)),
        ("bob", d(LvInsteadOfRv), ok(), Some(PRINTED_ANSWERS)),
        (
            "carol",
            d(SrgbMissing),
            d(PhongInsteadOfBlinn),
            Some(CORRECT_ANSWERS),
        ),
        (
            "dave",
            d(YFlipped),
            d(FlippedNormals),
            Some(CORRECT_ANSWERS),
        ),
        ("erin", d(ShadingFlat), d(ShadingGouraud), None),
        ("frank", Sub::Missing, ok(), Some(CORRECT_ANSWERS)),
        ("grace", Sub::WrongSize, ok(), Some(CORRECT_ANSWERS)),
        ("heidi", Sub::Corrupt, Sub::Corrupt, Some("ambient = \n")),
        (
            "ivan",
            Sub::Noisy(Deviations::NONE),
            Sub::Noisy(LightVectorReversed.into()),
            Some(CORRECT_ANSWERS),
        ),
        (
            "judy",
            Sub::EdgeShifted,
            Sub::Render(Deviations::from(MissingAmbient).with(LvInsteadOfRv)),
            Some(CORRECT_ANSWERS),
        ),
    ]
}

/// Writes the class into `dir` (which must exist): assignment.toml and submissions/.
pub fn generate(root: &Path, dir: &Path) {
    std::fs::write(dir.join("assignment.toml"), ASSIGNMENT).unwrap();
    let subs = dir.join("submissions");
    std::fs::create_dir_all(&subs).unwrap();
    std::fs::write(
        subs.join("README.txt"),
        "Not a student folder: grade batch lists it as ignored.\n",
    )
    .unwrap();
    let scenes = [
        (
            "sphere.png",
            root.join("fixtures/class/scenes/sphere_floor.toml"),
        ),
        (
            "cube.png",
            root.join("fixtures/class/scenes/cube_blinn.toml"),
        ),
    ];
    let renders: Vec<SceneRenders> = scenes
        .iter()
        .map(|(_, p)| {
            let s = load_scene(p).unwrap();
            let e = s.render.encoding;
            SceneRenders::new(s, e)
        })
        .collect();
    for (name, sphere, cube, answers) in students() {
        let sd = subs.join(name);
        std::fs::create_dir_all(&sd).unwrap();
        for ((file, path), (sub, rs)) in scenes.iter().zip([sphere, cube].iter().zip(&renders)) {
            let bytes = match sub {
                Sub::Render(d) => Some(codes_png(&rs.codes(*d))),
                Sub::Noisy(d) => Some(codes_png(&uniform_noise(&rs.codes(*d), 2, 5))),
                Sub::EdgeShifted => Some(codes_png(&edge_shift(&rs.codes(Deviations::NONE), 3).0)),
                Sub::Missing => None,
                Sub::WrongSize => {
                    let mut s = load_scene(path).unwrap();
                    s.camera.width = 64;
                    s.camera.height = 64;
                    let img = render(&s, &RenderOptions::default());
                    Some(codes_png(&Codes::encode(
                        &img,
                        rs.encoding(),
                        Deviations::NONE,
                    )))
                }
                Sub::Corrupt => {
                    let mut b = codes_png(&rs.codes(Deviations::NONE));
                    b.truncate(120);
                    Some(b)
                }
            };
            if let Some(b) = bytes {
                std::fs::write(sd.join(file), b).unwrap();
            }
        }
        if let Some(a) = answers {
            std::fs::write(sd.join("answers.toml"), a).unwrap();
        }
        let bsp = match name {
            "bob" => BSP_REVERSED,
            "carol" => BSP_PAINTER,
            "heidi" => BSP_UNSPLIT,
            _ => BSP_CORRECT,
        };
        std::fs::write(sd.join("bsp.txt"), bsp).unwrap();
    }
}
