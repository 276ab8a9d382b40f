//! `grade bsp` on the hand-worked exercise `fixtures/scenes/bsp_exercise.toml` (its comment derives
//! the tree and the orders for eyes E1..E4): correct orders, a wrong one at a named position with
//! the deciding plane and the eye's side, a valid painter's order that is not the tree's, invalid
//! names, the classic slips, and the exact 2D occlusion test against brute-force ray casting.

use glam::DVec2;
use phong_oracle::grade::bsp::{BspExercise, Verdict, hides_2d};
use phong_oracle::reference::bsp::{BuildOrder, Tree};
use phong_oracle::scene::load_segments;
use std::path::PathBuf;

fn exercise_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/bsp_exercise.toml")
}

fn ex(eye: [f64; 2]) -> BspExercise {
    BspExercise::load(&exercise_path(), &eye).unwrap()
}

/// The orders derived by hand in the fixture's comment.
const E1: ([f64; 2], &str) = ([8.0, 6.0], "1 3b 4b 5b 0 2 5ff 3f 4f 5fb");
const E2: ([f64; 2], &str) = ([2.0, -5.0], "2 5fb 4f 3f 5ff 0 5b 4b 3b 1");
const E3: ([f64; 2], &str) = ([0.0, 2.0], "1 5b 4b 3b 0 5fb 4f 3f 5ff 2");
const E4: ([f64; 2], &str) = ([4.0, -3.0], "2 5ff 3f 5fb 4f 0 3b 5b 4b 1");

#[test]
fn the_hand_derived_orders_pass() {
    for (eye, order) in [E1, E2, E3, E4] {
        let g = ex(eye).grade(order);
        assert!(g.pass, "{eye:?}: {}", g.explanation);
        assert_eq!(g.verdict, Verdict::Correct);
        assert_eq!((g.score, g.max_score), (1.0, 1.0));
        assert_eq!(g.diagnosis.mistake, None);
        // Commas and extra spaces are fine.
        assert!(
            ex(eye)
                .grade(&format!("  {} ", order.replace(' ', ", ")))
                .pass
        );
    }
}

#[test]
fn a_wrong_order_names_the_position_the_plane_and_the_eye_side() {
    // E1 with node 3f's two subtrees swapped: the eye is behind 3f's line (x = 4, front x < 4,
    // eye x = 8), so DrawTree draws front(3f) = 5ff, then 3f, then behind(3f) = 4f 5fb. The
    // student drew 4f 5fb 3f 5ff: position 7 should be 5ff. Seen from (8, 6), 5fb (on
    // x + y = 9) lies in front of 3f (x = 4, y 0..4) over part of its extent, so drawing 5fb first
    // is a painter's error too.
    let g = ex(E1.0).grade("1 3b 4b 5b 0 2 4f 5fb 3f 5ff");
    assert!(!g.pass);
    assert_eq!(g.verdict, Verdict::Wrong);
    let w = g.first_wrong.as_ref().unwrap();
    assert_eq!(
        (w.position, w.expected.as_str(), w.given.as_str()),
        (7, "5ff", "4f")
    );
    assert_eq!((w.node.as_str(), w.eye_side), ("3f", "back"));
    // Signed distance from x = 4 with normal (-1, 0): -(8) + 4 = -4.
    assert!((w.eye_distance + 4.0).abs() < 1e-12, "{}", w.eye_distance);
    assert_eq!(g.occlusion, Some(("5fb".to_string(), "3f".to_string())));
    assert_eq!(g.diagnosis.mistake.as_deref(), Some("eye_side_wrong"));
    for words in [
        "Position 7 should be 5ff, not 4f",
        "behind the plane of 3f",
        "5fb hides part of 3f",
    ] {
        assert!(
            g.explanation.contains(words),
            "{words:?}: {}",
            g.explanation
        );
    }
}

#[test]
fn a_valid_painters_order_that_is_not_the_trees_is_reported_as_such() {
    // E1 with 3f and 5ff swapped: from (8, 6), 5ff ((4,5)-(2,7), directions (-4,-1) and (-6,1))
    // and 3f ((4,0)-(4,4), directions (-4,-6) and (-4,-2)) do not overlap, so either order
    // paints the same picture; the tree's traversal puts 5ff first.
    let g = ex(E1.0).grade("1 3b 4b 5b 0 2 3f 5ff 4f 5fb");
    assert!(!g.pass);
    assert_eq!(g.score, 0.0);
    assert_eq!(g.verdict, Verdict::ValidPainterOrder);
    assert_eq!(g.first_wrong.as_ref().unwrap().position, 7);
    assert_eq!(
        g.diagnosis.mistake.as_deref(),
        Some("valid_painter_order_not_tree")
    );
    assert!(
        g.explanation.contains("valid painter's order"),
        "{}",
        g.explanation
    );
}

#[test]
fn the_eye_on_a_plane_taking_the_first_branch_is_recognised() {
    // E4 lies on 3b's line (x = 4). Taking DrawTree's first branch there gives behind(3b) before
    // 3b: ... 0 5b 4b 3b 1 instead of 0 3b 5b 4b 1 (3b has no front subtree).
    let g = ex(E4.0).grade("2 5ff 3f 5fb 4f 0 5b 4b 3b 1");
    assert!(!g.pass);
    assert_eq!(
        g.diagnosis.mistake.as_deref(),
        Some("eye_on_plane_first_branch")
    );
    let w = g.first_wrong.unwrap();
    assert_eq!((w.position, w.node.as_str(), w.eye_side), (7, "3b", "on"));
}

#[test]
fn front_to_back_is_recognised() {
    let reversed: Vec<&str> = E2.1.split(' ').rev().collect();
    let g = ex(E2.0).grade(&reversed.join(" "));
    assert_eq!(g.verdict, Verdict::Wrong);
    assert_eq!(g.diagnosis.mistake.as_deref(), Some("front_to_back"));
    assert_eq!(g.first_wrong.unwrap().position, 1);
}

#[test]
fn invalid_names_are_listed() {
    // Unsplit 3, 5f twice, 5fb missing.
    let g = ex(E1.0).grade("1 3 4b 5b 0 2 5ff 3f 4f 5ff");
    assert_eq!(g.verdict, Verdict::InvalidNames);
    for w in [
        "not fragments of the tree: 3",
        "given more than once: 5ff",
        "missing: 3b 5fb",
        "5 -> 5f and 5b",
    ] {
        assert!(g.explanation.contains(w), "{w:?}: {}", g.explanation);
    }
    assert!(!ex(E1.0).grade("").pass);
}

#[test]
fn the_wrong_eye_dimension_is_an_error_naming_the_file() {
    let e = BspExercise::load(&exercise_path(), &[1.0, 2.0, 3.0])
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("bsp_exercise.toml") && e.to_string().contains("X,Y"),
        "{e}"
    );
}

#[test]
fn three_d_orders_are_checked_against_the_traversal() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/cube_two_lights.toml");
    let eye = [2.2, 1.8, 3.0];
    let s = phong_oracle::scene::load_scene(&p).unwrap();
    let tree = Tree::from_scene(&s, BuildOrder::Textbook);
    let order: Vec<&str> = tree.order_names(glam::DVec3::from_array(eye));
    let x = BspExercise::load(&p, &eye).unwrap();
    assert!(x.grade(&order.join(" ")).pass);
    let mut wrong = order.clone();
    wrong.swap(0, 1);
    let g = x.grade(&wrong.join(" "));
    assert_eq!(g.verdict, Verdict::Wrong);
    assert_eq!(g.first_wrong.unwrap().position, 1);
}

#[test]
fn occlusion_test_agrees_with_brute_force_ray_casting() {
    // For several eyes, cast 20,000 rays around the eye; a pair (a, b) with a nearer on some ray
    // that hits both (away from end points) must be "a hides b", and a pair never hit together
    // must not overlap.
    let s = load_segments(&exercise_path()).unwrap();
    let tree = Tree::from_segments(&s, BuildOrder::Textbook);
    let n = tree.fragments().len();
    for eye in [
        [8.0, 6.0],
        [2.0, -5.0],
        [0.0, 2.0],
        [4.0, -3.0],
        [-3.0, 9.0],
        [6.5, 0.5],
    ] {
        let e = DVec2::from_array(eye);
        let mut seen = vec![vec![false; n]; n];
        for k in 0..20_000 {
            let t = (k as f64 + 0.5) / 20_000.0 * std::f64::consts::TAU;
            let d = DVec2::new(t.cos(), t.sin());
            let mut hits: Vec<(f64, usize)> = Vec::new();
            for f in 0..n {
                let v = tree.vertices(f);
                let seg = v[1] - v[0];
                let den = d.perp_dot(seg);
                if den.abs() < 1e-12 {
                    continue;
                }
                let w = v[0] - e;
                let (tt, u) = (w.perp_dot(seg) / den, w.perp_dot(d) / den);
                // Strictly inside the segment, so shared end points do not count.
                if tt > 0.0 && u > 1e-6 && u < 1.0 - 1e-6 {
                    hits.push((tt, f));
                }
            }
            hits.sort_by(|a, b| a.0.total_cmp(&b.0));
            for i in 0..hits.len() {
                for j in i + 1..hits.len() {
                    seen[hits[i].1][hits[j].1] = true;
                }
            }
        }
        for (a, row) in seen.iter().enumerate() {
            for (b, &seen_ab) in row.iter().enumerate() {
                if a == b {
                    continue;
                }
                let h = hides_2d(tree.vertices(a), tree.vertices(b), e);
                let (na, nb) = (&tree.fragment(a).name, &tree.fragment(b).name);
                if seen_ab {
                    assert_eq!(h, Some(true), "eye {eye:?}: rays see {na} in front of {nb}");
                }
                if h == Some(true) {
                    assert!(
                        seen[a][b],
                        "eye {eye:?}: {na} hides {nb} but no ray sees it"
                    );
                }
            }
        }
    }
}
