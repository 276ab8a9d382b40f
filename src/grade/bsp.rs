//! `grade bsp`: a student's back-to-front order for an eye, checked against the BSP tree built in
//! the exercise's (textbook) build order and traversed with DrawTree (SPEC section 6, module
//! [`crate::reference::bsp`]).
//!
//! Verdicts:
//! - **correct**: the order is the tree's traversal, name for name (`5f`, `5fb`, ...);
//! - **not a valid order**: a name that is not a fragment, a fragment twice or missing;
//! - **valid painter's order, not the tree's** (2D exercises): no fragment is drawn before one it
//!   hides from the eye (exact test below), so the picture would be right, but it is not what
//!   DrawTree gives for this tree;
//! - **wrong**: it differs from the traversal and (2D) some fragment is drawn before one it
//!   hides.
//!
//! Every wrong answer names the first wrong position and why: the node whose plane decides
//! between the expected and the given fragment, the side of that plane the eye is on (with its
//! signed distance), and which subtree DrawTree therefore draws first.
//!
//! **Occlusion in 2D** (exact up to rounding): segment A hides part of B from eye E when their
//! angular intervals seen from E overlap with positive width and, along the ray through the
//! middle of the overlap, A is nearer. BSP fragments never cross (straddlers are split), so one
//! ray decides for the whole overlap. Fragments sharing only an end point, or seen edge-on (the
//! eye on their line), hide nothing.
//!
//! Score (a choice): all the task's points for the tree's order, none otherwise; the exercise
//! asks for the traversal, and a valid painter's order is reported as such so that a grader can
//! give credit by hand. For 3D scenes the painter's-order test is not made (it needs polygon
//! clipping in the image plane); the order is compared with the traversal only.

use super::Diagnosis;
use crate::reference::bsp::{BuildOrder, FragmentId, NodeId, Point, Side, Tree};
use crate::scene::{self, SceneError, SceneFile};
use crate::tolerance::GRADE_BSP_ZERO_SINE;
use glam::{DVec2, DVec3};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A BSP exercise: the tree of a 2D segment file or a 3D scene, and the eye.
pub enum BspExercise {
    Segments {
        path: PathBuf,
        tree: Tree<DVec2>,
        eye: DVec2,
    },
    Scene {
        path: PathBuf,
        tree: Tree<DVec3>,
        eye: DVec3,
    },
}

/// The verdict on an order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Correct,
    InvalidNames,
    ValidPainterOrder,
    Wrong,
}

/// Where and why an order first leaves the tree's traversal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FirstWrong {
    /// 1-based position in the order.
    pub position: usize,
    pub expected: String,
    pub given: String,
    /// The node whose plane decides between them (its splitter's name).
    pub node: String,
    /// The eye's side of that plane: "front", "back" or "on".
    pub eye_side: &'static str,
    /// The eye's signed distance from the plane (world units; positive in front).
    pub eye_distance: f64,
}

/// The grade of a BSP order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BspGrade {
    pub score: f64,
    pub max_score: f64,
    pub pass: bool,
    pub verdict: Verdict,
    pub expected: Vec<String>,
    pub given: Vec<String>,
    pub first_wrong: Option<FirstWrong>,
    /// A pair of the given order that breaks the painter's rule (2D): the first is drawn before
    /// the second but hides part of it from the eye.
    pub occlusion: Option<(String, String)>,
    pub explanation: String,
    pub diagnosis: Diagnosis,
}

fn fmt_vec(v: &[f64]) -> String {
    // `+ 0.0` turns a rounded -0 into 0.
    let parts: Vec<String> = v
        .iter()
        .map(|x| format!("{}", (x * 1e6).round() / 1e6 + 0.0))
        .collect();
    format!("({})", parts.join(", "))
}

impl BspExercise {
    /// Loads the exercise: a 2D segment file with a 2-coordinate eye, or a 3D scene with a
    /// 3-coordinate one. The tree is built in the textbook order.
    pub fn load(path: &Path, eye: &[f64]) -> Result<BspExercise, SceneError> {
        match (scene::load(path)?, eye) {
            (SceneFile::Segments(s), &[x, y]) => Ok(BspExercise::Segments {
                path: path.into(),
                tree: Tree::from_segments(&s, BuildOrder::Textbook),
                eye: DVec2::new(x, y),
            }),
            (SceneFile::Scene(s), &[x, y, z]) => Ok(BspExercise::Scene {
                path: path.into(),
                tree: Tree::from_scene(&s, BuildOrder::Textbook),
                eye: DVec3::new(x, y, z),
            }),
            (SceneFile::Segments(_), _) => Err(SceneError::new(
                path,
                None,
                Some("eye"),
                format!(
                    "a 2D segment file needs an eye X,Y, got {} numbers",
                    eye.len()
                ),
            )),
            (SceneFile::Scene(_), _) => Err(SceneError::new(
                path,
                None,
                Some("eye"),
                format!("a 3D scene needs an eye X,Y,Z, got {} numbers", eye.len()),
            )),
        }
    }

    pub fn path(&self) -> &Path {
        match self {
            BspExercise::Segments { path, .. } | BspExercise::Scene { path, .. } => path,
        }
    }

    /// Grades an order given as names separated by spaces or commas (back to front).
    pub fn grade(&self, order: &str) -> BspGrade {
        let given: Vec<String> = order
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .map(str::to_owned)
            .collect();
        match self {
            BspExercise::Segments { tree, eye, .. } => grade_order(
                tree,
                *eye,
                given,
                |v| v.to_array().to_vec(),
                Some(|a, b| hides_2d(tree.vertices(a), tree.vertices(b), *eye)),
            ),
            BspExercise::Scene { tree, eye, .. } => grade_order(
                tree,
                *eye,
                given,
                |v| v.to_array().to_vec(),
                None::<fn(FragmentId, FragmentId) -> Option<bool>>,
            ),
        }
    }
}

/// Whether segment `a` hides part of segment `b` from `eye`: Some(true) / Some(false), or None
/// when they do not overlap as seen from the eye (see the module docs). For segments that do not
/// cross each other (BSP fragments).
pub fn hides_2d(a: &[DVec2], b: &[DVec2], eye: DVec2) -> Option<bool> {
    let cross = |u: DVec2, v: DVec2| u.x * v.y - u.y * v.x;
    // A segment's cone from the eye, counter-clockwise (start, end), None when seen edge-on.
    let cone = |s: &[DVec2]| {
        let (u, v) = ((s[0] - eye).try_normalize()?, (s[1] - eye).try_normalize()?);
        let c = cross(u, v);
        if c.abs() <= GRADE_BSP_ZERO_SINE {
            return None;
        }
        Some(if c > 0.0 { (u, v) } else { (v, u) })
    };
    let (ca, cb) = (cone(a)?, cone(b)?);
    let inside = |d: DVec2, c: (DVec2, DVec2)| cross(c.0, d) >= 0.0 && cross(d, c.1) >= 0.0;
    let start = if inside(ca.0, cb) {
        ca.0
    } else if inside(cb.0, ca) {
        cb.0
    } else {
        return None;
    };
    let end = if inside(ca.1, cb) {
        ca.1
    } else if inside(cb.1, ca) {
        cb.1
    } else {
        return None;
    };
    // The overlap must have positive width (not just a shared end point).
    if cross(start, end) <= GRADE_BSP_ZERO_SINE {
        return None;
    }
    let d = start + end;
    let hit = |s: &[DVec2]| {
        let e = s[1] - s[0];
        let den = cross(d, e);
        (den != 0.0).then(|| cross(s[0] - eye, e) / den)
    };
    let (ta, tb) = (hit(a)?, hit(b)?);
    Some(ta < tb)
}

/// The node of every fragment, and the parent of every node.
fn structure<P: Point>(tree: &Tree<P>) -> (Vec<NodeId>, Vec<Option<NodeId>>) {
    let mut node_of = vec![0; tree.fragments().len()];
    let mut parent = vec![None; tree.nodes().len()];
    for (id, n) in tree.nodes().iter().enumerate() {
        for &f in &n.fragments {
            node_of[f] = id;
        }
        for c in [n.front, n.back].into_iter().flatten() {
            parent[c] = Some(id);
        }
    }
    (node_of, parent)
}

fn path_to_root(mut n: NodeId, parent: &[Option<NodeId>]) -> Vec<NodeId> {
    let mut p = vec![n];
    while let Some(q) = parent[n] {
        p.push(q);
        n = q;
    }
    p.reverse();
    p
}

/// Grades `given` against the traversal of `tree` for `eye`. `coords` spells a vector for
/// messages; `hides(a, b)` (when the painter's test is available) says whether fragment a hides
/// part of b from the eye (None: they do not overlap as seen from it).
fn grade_order<P: Point>(
    tree: &Tree<P>,
    eye: P,
    given: Vec<String>,
    coords: impl Fn(P) -> Vec<f64>,
    hides: Option<impl Fn(FragmentId, FragmentId) -> Option<bool>>,
) -> BspGrade {
    let order = tree.order(eye);
    let expected: Vec<String> = order
        .iter()
        .map(|&f| tree.fragment(f).name.clone())
        .collect();
    let id_of = |name: &str| tree.fragments().iter().position(|f| f.name == name);
    let done =
        |verdict: Verdict, first_wrong, occlusion, explanation: String, mistake: Option<&str>| {
            let pass = verdict == Verdict::Correct;
            BspGrade {
                score: if pass { 1.0 } else { 0.0 },
                max_score: 1.0,
                pass,
                verdict,
                expected: expected.clone(),
                given: given.clone(),
                first_wrong,
                occlusion,
                diagnosis: Diagnosis {
                    mistake: mistake.map(str::to_owned),
                    explanation: explanation.clone(),
                    candidates: Vec::new(),
                },
                explanation,
            }
        };
    if given == expected {
        return done(
            Verdict::Correct,
            None,
            None,
            format!(
                "Correct: the tree's back-to-front order for this eye ({} fragments).",
                expected.len()
            ),
            None,
        );
    }
    // Names: each a fragment, each once, all of them.
    let unknown: Vec<&str> = given
        .iter()
        .filter(|g| id_of(g).is_none())
        .map(String::as_str)
        .collect();
    let mut seen = std::collections::HashSet::new();
    let twice: Vec<&str> = given
        .iter()
        .filter(|g| !seen.insert(g.as_str()))
        .map(String::as_str)
        .collect();
    let missing: Vec<&str> = expected
        .iter()
        .filter(|e| !given.contains(e))
        .map(String::as_str)
        .collect();
    if !unknown.is_empty() || !twice.is_empty() || !missing.is_empty() {
        let mut parts = Vec::new();
        if !unknown.is_empty() {
            parts.push(format!("not fragments of the tree: {}", unknown.join(" ")));
        }
        if !twice.is_empty() {
            parts.push(format!("given more than once: {}", twice.join(" ")));
        }
        if !missing.is_empty() {
            parts.push(format!("missing: {}", missing.join(" ")));
        }
        let split = tree
            .fragments()
            .iter()
            .any(|f| f.name.ends_with(['f', 'b']));
        let hint = if split {
            " Split polygons are named by their parts (5 -> 5f and 5b, 5f -> 5ff and 5fb)."
        } else {
            ""
        };
        return done(
            Verdict::InvalidNames,
            None,
            None,
            format!(
                "Not an order of this tree's {} fragments: {}.{hint} The tree's fragments are: {}.",
                expected.len(),
                parts.join("; "),
                {
                    let mut names = expected.clone();
                    names.sort();
                    names.join(" ")
                }
            ),
            None,
        );
    }
    // First wrong position and why.
    let i = given
        .iter()
        .zip(&expected)
        .position(|(g, e)| g != e)
        .unwrap_or(0);
    let (e, g) = (order[i], id_of(&given[i]).unwrap_or(0));
    let (node_of, parent) = structure(tree);
    let (pe, pg) = (
        path_to_root(node_of[e], &parent),
        path_to_root(node_of[g], &parent),
    );
    let k = pe.iter().zip(&pg).take_while(|(a, b)| a == b).count();
    let n = pe[k - 1];
    let node = &tree.node(n);
    let side = tree.eye_side(n, eye);
    let dist = node.plane.distance(eye);
    let name = tree.node_name(n).to_string();
    let (first, second) = if side == Side::Front {
        ("back", "front")
    } else {
        ("front", "back")
    };
    let side_words = match side {
        Side::Front => "in front of",
        Side::Back => "behind",
        Side::On => "on",
    };
    let sub_of = |path: &[NodeId]| -> &'static str {
        match path.get(k) {
            None => "node",
            Some(&c) if Some(c) == node.front => "front",
            Some(_) => "back",
        }
    };
    let (se, sg) = (sub_of(&pe), sub_of(&pg));
    let why = if se == "node" && sg == "node" {
        format!(
            "both lie in the plane of node {name} and are drawn in list order ({} before {})",
            tree.fragment(e).name,
            tree.fragment(g).name
        )
    } else {
        let place = |s: &str, f: FragmentId| {
            if s == "node" {
                format!("{} is node {name} itself", tree.fragment(f).name)
            } else {
                format!(
                    "{} is in the {s} subtree of node {name}",
                    tree.fragment(f).name
                )
            }
        };
        format!(
            "{} and {}; the eye is {side_words} the plane of {name} (normal {}, signed distance \
             {}), so DrawTree draws the {first} subtree, then {name}, then the {second} subtree",
            place(se, e),
            place(sg, g),
            fmt_vec(&coords(node.plane.normal)),
            (dist * 1e6).round() / 1e6 + 0.0,
        )
    };
    let first_wrong = FirstWrong {
        position: i + 1,
        expected: expected[i].clone(),
        given: given[i].clone(),
        node: name.clone(),
        eye_side: side.as_str(),
        eye_distance: dist,
    };
    let where_ = format!(
        "Position {} should be {}, not {}: {why}.",
        i + 1,
        expected[i],
        given[i]
    );
    // The classic slips, recognised by the order they produce: every side taken the wrong way
    // (front to back), or one node's side taken the wrong way (the eye on a plane taking the
    // first branch is the same slip at that node).
    let names_of = |o: Vec<FragmentId>| -> Vec<String> {
        o.into_iter()
            .map(|f| tree.fragment(f).name.clone())
            .collect()
    };
    let sides = tree.eye_sides(eye);
    let flip = |s: Side| {
        if s == Side::Front {
            Side::Back
        } else {
            Side::Front
        }
    };
    let mut slip: Option<(String, String)> = None;
    if given.iter().rev().eq(expected.iter()) {
        slip = Some((
            "front_to_back".into(),
            "The order is the traversal reversed: drawn front to back (DrawTree's two branches \
             swapped, or the eye's side taken the wrong way at every node)."
                .into(),
        ));
    } else {
        for (id, &sd) in sides.iter().enumerate() {
            let mut alt = sides.clone();
            alt[id] = flip(sd);
            if names_of(tree.order_for_sides(&alt)) == given {
                let nm = tree.node_name(id);
                slip = Some(if sd == Side::On {
                    (
                        "eye_on_plane_first_branch".into(),
                        format!(
                            "The eye lies on the plane of node {nm}; there DrawTree takes the \
                             second branch (front subtree, node, back subtree), as for an eye behind it."
                        ),
                    )
                } else {
                    (
                        "eye_side_wrong".into(),
                        format!(
                            "The order is the traversal with the eye's side of node {nm}'s plane \
                             taken the wrong way (the eye is {} it).",
                            if sd == Side::Front {
                                "in front of"
                            } else {
                                "behind"
                            }
                        ),
                    )
                });
                break;
            }
        }
    }
    // Painter's rule: nothing drawn before a fragment it hides.
    let ids: Vec<FragmentId> = given.iter().filter_map(|g| id_of(g)).collect();
    let decided = hides.is_some();
    let mut violation = None;
    if let Some(hides) = &hides {
        'outer: for (a_i, &a) in ids.iter().enumerate() {
            for &b in &ids[a_i + 1..] {
                if hides(a, b) == Some(true) {
                    violation =
                        Some((tree.fragment(a).name.clone(), tree.fragment(b).name.clone()));
                    break 'outer;
                }
            }
        }
    }
    let (slip_id, slip_text) = match &slip {
        Some((id, t)) => (Some(id.as_str()), format!(" {t}")),
        None => (None, String::new()),
    };
    match (&violation, decided) {
        (None, true) => done(
            Verdict::ValidPainterOrder,
            Some(first_wrong),
            None,
            format!(
                "A valid painter's order for this eye (no fragment is drawn before one that it \
                 hides), but not the tree's traversal. {where_}{slip_text} The tree's order: {}.",
                expected.join(" ")
            ),
            slip_id.or(Some("valid_painter_order_not_tree")),
        ),
        (Some((a, b)), _) => done(
            Verdict::Wrong,
            Some(first_wrong),
            violation.clone(),
            format!(
                "{where_} As drawn, {a} comes before {b}, but {a} hides part of {b} from the eye, \
                 so {b} would be painted over it.{slip_text} The tree's order: {}.",
                expected.join(" ")
            ),
            slip_id,
        ),
        (None, false) => done(
            Verdict::Wrong,
            Some(first_wrong),
            None,
            format!(
                "{where_}{slip_text} The tree's order: {}.",
                expected.join(" ")
            ),
            slip_id,
        ),
    }
}
