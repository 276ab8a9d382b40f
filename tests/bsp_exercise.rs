//! The 2D textbook exercise `fixtures/scenes/bsp_exercise.toml`: the tree, the four orders and
//! the trace derived by hand in the fixture's comment, through the library and the command line.

use glam::DVec2;
use phong_oracle::reference::bsp::{BuildOrder, Side, Tree, first_mismatch};
use phong_oracle::scene;
use std::path::Path;
use std::process::Command;

const FIXTURE: &str = "fixtures/scenes/bsp_exercise.toml";

fn tree() -> Tree<DVec2> {
    let s = scene::load_segments(Path::new(FIXTURE)).expect("fixture loads");
    Tree::from_segments(&s, BuildOrder::Textbook)
}

/// (eye, order) as derived by hand in the fixture's comment.
const ORDERS: [((f64, f64), &str); 4] = [
    ((8.0, 6.0), "1 3b 4b 5b 0 2 5ff 3f 4f 5fb"),
    ((2.0, -5.0), "2 5fb 4f 3f 5ff 0 5b 4b 3b 1"),
    ((0.0, 2.0), "1 5b 4b 3b 0 5fb 4f 3f 5ff 2"),
    ((4.0, -3.0), "2 5ff 3f 5fb 4f 0 3b 5b 4b 1"),
];

#[test]
fn tree_is_the_hand_built_one() {
    let t = tree();
    // (node, front child, back child) by name, from the fixture's drawing.
    let expect = [
        ("0", Some("2"), Some("1")),
        ("2", Some("3f"), None),
        ("3f", Some("5ff"), Some("4f")),
        ("5ff", None, None),
        ("4f", Some("5fb"), None),
        ("5fb", None, None),
        ("1", None, Some("3b")),
        ("3b", None, Some("4b")),
        ("4b", Some("5b"), None),
        ("5b", None, None),
    ];
    assert_eq!(t.nodes().len(), expect.len());
    for (id, (name, front, back)) in expect.iter().enumerate() {
        let n = t.node(id);
        assert_eq!(t.node_name(id), *name, "node {id} (preorder)");
        assert_eq!(n.front.map(|c| t.node_name(c)), *front, "front of {name}");
        assert_eq!(n.back.map(|c| t.node_name(c)), *back, "back of {name}");
        assert_eq!(
            n.fragments.len(),
            1,
            "no coplanar segments in this exercise"
        );
    }
    assert_eq!(t.fragments().len(), 10);
    assert_eq!(t.splits(), 4);
    assert_eq!(t.depth(), 5);
    assert!(t.skipped().is_empty());
    // The split points, exactly (all are exact in binary: the crossings are at integers).
    let at = |name: &str| {
        let f = t
            .fragments()
            .iter()
            .position(|f| f.name == name)
            .expect(name);
        t.vertices(f).to_vec()
    };
    let p = |x: f64, y: f64| DVec2::new(x, y);
    assert_eq!(at("3b"), vec![p(4.0, -2.0), p(4.0, 0.0)]);
    assert_eq!(at("3f"), vec![p(4.0, 0.0), p(4.0, 4.0)]);
    assert_eq!(at("4f"), vec![p(5.0, 1.0), p(6.0, 0.0)]);
    assert_eq!(at("5b"), vec![p(10.0, -1.0), p(9.0, 0.0)]);
    assert_eq!(at("5fb"), vec![p(9.0, 0.0), p(4.0, 5.0)]);
    assert_eq!(at("5ff"), vec![p(4.0, 5.0), p(2.0, 7.0)]);
}

#[test]
fn the_four_hand_derived_orders() {
    let t = tree();
    for ((x, y), want) in ORDERS {
        let got = t.order_names(DVec2::new(x, y)).join(" ");
        assert_eq!(got, want, "eye ({x}, {y})");
    }
}

#[test]
fn eye_on_a_line_takes_the_second_branch() {
    let t = tree();
    let eye = DVec2::new(4.0, -3.0);
    let on: Vec<&str> = (0..t.nodes().len())
        .filter(|&id| t.eye_side(id, eye) == Side::On)
        .map(|id| t.node_name(id))
        .collect();
    assert_eq!(on, ["3f", "3b"]);
    // Had "on" taken the first branch, 3f's subtree would read 4f-side first: the order differs.
    assert_ne!(t.order_names(eye).join(" "), "2 5fb 4f 3f 5ff 0 5b 4b 3b 1");
}

#[test]
fn trace_expands_one_call_per_line_as_derived() {
    let t = tree();
    let trace = t.trace(DVec2::new(4.0, -3.0)).expect("small tree");
    let want = [
        "front(0) 0 behind(0)",
        "2 front(2) 0 behind(0)",
        "2 front(3f) 3f behind(3f) 0 behind(0)",
        "2 5ff 3f behind(3f) 0 behind(0)",
        "2 5ff 3f front(4f) 4f 0 behind(0)",
        "2 5ff 3f 5fb 4f 0 behind(0)",
        "2 5ff 3f 5fb 4f 0 behind(1) 1",
        "2 5ff 3f 5fb 4f 0 3b behind(3b) 1",
        "2 5ff 3f 5fb 4f 0 3b front(4b) 4b 1",
        "2 5ff 3f 5fb 4f 0 3b 5b 4b 1",
    ];
    assert_eq!(trace, want);
}

#[test]
fn a_wrong_order_is_caught_at_its_first_wrong_position() {
    let t = tree();
    let expected = t.order_names(DVec2::new(8.0, 6.0));
    // The classic slip: drawing the node before its back subtree at node 3f.
    let proposed = "1 3b 4b 5b 0 2 3f 5ff 4f 5fb";
    let words: Vec<&str> = proposed.split(' ').collect();
    let m = first_mismatch(&expected, &words).expect("differs");
    assert_eq!(m.position, 6);
    assert_eq!(m.expected.as_deref(), Some("5ff"));
    assert_eq!(m.found.as_deref(), Some("3f"));
    assert_eq!(first_mismatch(&expected, &expected), None);
    let short = first_mismatch(&expected, &words[..3]).expect("too short");
    assert_eq!((short.position, short.found), (3, None));
}

fn cli(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cli_json_gives_the_orders() {
    for ((x, y), want) in ORDERS {
        let eye = format!("{x},{y}");
        let (code, out, err) = cli(&["bsp", FIXTURE, "--eye", &eye, "--json"]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
        let order: Vec<&str> = v["order"]
            .as_array()
            .expect("order")
            .iter()
            .map(|s| s.as_str().expect("name"))
            .collect();
        assert_eq!(order.join(" "), want, "eye {eye}");
        assert_eq!(v["fragments"], 10);
        assert_eq!(v["depth"], 5);
        assert_eq!(v["splits"], 4);
        assert_eq!(v["tree"]["nodes"].as_array().expect("nodes").len(), 10);
    }
}

#[test]
fn cli_human_report_and_trace() {
    let (code, out, err) = cli(&["bsp", FIXTURE, "--eye", "4,-3", "--trace"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("2 5ff 3f front(4f) 4f 0 behind(0)"), "{out}");
    assert!(
        out.contains("10 fragments (4 splits), depth 5, 0 skipped"),
        "{out}"
    );
    assert!(out.contains("`-- back: 4f"), "{out}");
}

#[test]
fn cli_errors_exit_2_naming_the_problem() {
    let (code, _, err) = cli(&["bsp", FIXTURE]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bsp_exercise.toml") && err.contains("--eye X,Y"),
        "{err}"
    );
    let (code, _, err) = cli(&["bsp", FIXTURE, "--eye", "1,2,3"]);
    assert_eq!(code, 2);
    assert!(err.contains("X,Y"), "{err}");
    let (code, _, err) = cli(&["bsp", FIXTURE, "--eye", "1,nan"]);
    assert_eq!(code, 2);
    assert!(err.contains("finite"), "{err}");
    let (code, _, err) = cli(&["bsp", "fixtures/scenes/no_such_file.toml", "--eye", "1,2"]);
    assert_eq!(code, 2);
    assert!(err.contains("no_such_file.toml"), "{err}");
}
