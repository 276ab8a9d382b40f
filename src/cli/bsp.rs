//! `phong-oracle bsp SCENE --eye X,Y,Z|X,Y [--trace] [--json] [--heuristic]`: the BSP tree of a
//! scene (3D triangles) or a 2D segment exercise, and its back-to-front order for one eye.

use super::{Outcome, args};
use anyhow::{Context, anyhow};
use indicatif::{ProgressBar, ProgressStyle};
use phong_oracle::reference::bsp::{BuildOrder, Point, Side, Tree, traverse::TRACE_MAX_NODES};
use phong_oracle::scene::{self, SceneFile};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The scene file: a 3D scene (its triangles are the polygons, named "0", "1", ... in draw
    /// order) or a 2D exercise of [[segment]]s (named by the file).
    scene: PathBuf,
    /// The eye: X,Y,Z for a 3D scene (default: the scene's [camera] eye), X,Y for a 2D file.
    #[arg(long, allow_hyphen_values = true)]
    eye: Option<String>,
    /// Also print DrawTree's recursion, one expanded call per line, as the tutorial works it.
    #[arg(long)]
    trace: bool,
    /// Pick each node among a few candidates (fewer splits, smaller depth) instead of the
    /// textbook's first polygon of the list.
    #[arg(long)]
    heuristic: bool,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    json: bool,
}

/// Trees deeper than this print as a table (one line per node) rather than an indented drawing.
const DRAWING_MAX_DEPTH: usize = 48;
/// Inputs from this many polygons get a progress spinner while the tree is built.
const SPINNER_MIN_POLYGONS: usize = 20_000;

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    let order = if a.heuristic {
        BuildOrder::Heuristic
    } else {
        BuildOrder::Textbook
    };
    match scene::load(&a.scene)? {
        SceneFile::Scene(s) => {
            let eye = match &a.eye {
                Some(e) => {
                    args::vec3(e).map_err(|m| anyhow!("--eye: {m} (a 3D scene needs X,Y,Z)"))?
                }
                None => s.camera.eye,
            };
            let polys = phong_oracle::reference::bsp::scene_polygons(&s);
            let tree = build(&polys, order);
            report(&a, "3D", "triangles", &tree, eye)
        }
        SceneFile::Segments(s) => {
            let Some(e) = &a.eye else {
                return Err(anyhow!(
                    "{}: a 2D segment file needs --eye X,Y",
                    a.scene.display()
                ));
            };
            let eye =
                args::vec2(e).map_err(|m| anyhow!("--eye: {m} (a 2D segment file needs X,Y)"))?;
            let polys = phong_oracle::reference::bsp::segments::segment_polygons(&s);
            let tree = build(&polys, order);
            report(&a, "2D", "segments", &tree, eye)
        }
    }
}

fn build<P: Point>(
    polys: &[phong_oracle::reference::bsp::InputPolygon<P>],
    order: BuildOrder,
) -> Tree<P> {
    if polys.len() < SPINNER_MIN_POLYGONS {
        return Tree::build(polys, order);
    }
    // Hidden automatically when stderr is not a terminal.
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} building BSP tree: {msg}").expect("template"),
    );
    let tree = Tree::build_with_progress(polys, order, &mut |n| {
        bar.set_message(format!("{n} nodes"));
        bar.tick();
    });
    bar.finish_and_clear();
    tree
}

fn coords<P: Point>(p: P) -> String {
    let c: Vec<String> = p.coords().iter().map(|x| format!("{x}")).collect();
    format!("({})", c.join(", "))
}

fn report<P: Point>(
    a: &Args,
    dim: &str,
    what: &str,
    tree: &Tree<P>,
    eye: P,
) -> anyhow::Result<Outcome> {
    let order = tree.order_names(eye);
    let sides = tree.eye_sides(eye);
    let trace = if a.trace {
        Some(tree.trace(eye).ok_or_else(|| {
            anyhow!(
                "{}: --trace writes one line per node and is limited to trees of {TRACE_MAX_NODES} nodes; this one has {}",
                a.scene.display(),
                tree.nodes().len()
            )
        })?)
    } else {
        None
    };
    let skipped: Vec<String> = tree.skipped().iter().map(|i| i.to_string()).collect();
    if a.json {
        let nodes: Vec<Value> = tree
            .nodes()
            .iter()
            .enumerate()
            .map(|(id, n)| {
                json!({
                    "id": id,
                    "name": tree.node_name(id),
                    "fragments": n.fragments.iter().map(|&f| tree.fragment(f).name.as_str()).collect::<Vec<_>>(),
                    "sources": n.fragments.iter().map(|&f| tree.fragment(f).source).collect::<Vec<_>>(),
                    "plane": {"normal": n.plane.normal.coords(), "offset": n.plane.offset},
                    "front": n.front,
                    "back": n.back,
                    "depth": n.depth,
                    "eye_side": sides[id].as_str(),
                })
            })
            .collect();
        let mut out = json!({
            "scene": path_str(&a.scene),
            "dimension": P::DIM,
            "eye": eye.coords(),
            "build_order": match tree.build_order() { BuildOrder::Textbook => "textbook", BuildOrder::Heuristic => "heuristic" },
            "order": order,
            "fragments": tree.fragments().len(),
            "depth": tree.depth(),
            "splits": tree.splits(),
            "inputs": tree.inputs(),
            "skipped": skipped,
            "thickness": tree.thickness(),
            "tree": {"root": tree.root(), "nodes": nodes},
        });
        if let Some(t) = trace {
            out["trace"] = json!(t);
        }
        println!("{}", serde_json::to_string_pretty(&out).context("JSON")?);
        return Ok(Outcome::Pass);
    }
    let mut s = String::new();
    let kind = match tree.build_order() {
        BuildOrder::Textbook => "textbook order",
        BuildOrder::Heuristic => "heuristic order",
    };
    writeln!(
        s,
        "BSP tree of {} ({dim}, {} {what}, {kind})",
        a.scene.display(),
        tree.inputs()
    )?;
    writeln!(
        s,
        "plane thickness {:.3e} (scene size {:.6})",
        tree.thickness(),
        tree.size()
    )?;
    if !skipped.is_empty() {
        writeln!(s, "skipped (degenerate, no plane): {}", skipped.join(" "))?;
    }
    writeln!(s)?;
    write_tree(&mut s, tree, &sides)?;
    writeln!(s)?;
    if let Some(t) = trace {
        writeln!(s, "trace from eye {}:", coords(eye))?;
        for line in t {
            writeln!(s, "  {line}")?;
        }
        writeln!(s)?;
    }
    writeln!(s, "order from eye {} (back to front):", coords(eye))?;
    writeln!(s, "  {}", order.join(" "))?;
    writeln!(s)?;
    writeln!(
        s,
        "{} fragments ({} splits), depth {}, {} skipped",
        tree.fragments().len(),
        tree.splits(),
        tree.depth(),
        skipped.len()
    )?;
    print!("{s}");
    Ok(Outcome::Pass)
}

fn path_str(p: &Path) -> String {
    p.display().to_string()
}

fn side_word(s: Side) -> &'static str {
    match s {
        Side::Front => "eye in front",
        Side::Back => "eye behind",
        Side::On => "eye on plane",
    }
}

/// The tree, front child first: an indented drawing, or a table for deep trees. Iterative.
fn write_tree<P: Point>(s: &mut String, tree: &Tree<P>, sides: &[Side]) -> std::fmt::Result {
    let Some(root) = tree.root() else {
        return writeln!(s, "tree: empty");
    };
    let label = |id: usize| {
        let n = tree.node(id);
        let mut l = tree.node_name(id).to_string();
        if n.fragments.len() > 1 {
            let more: Vec<&str> = n.fragments[1..]
                .iter()
                .map(|&f| tree.fragment(f).name.as_str())
                .collect();
            write!(l, " (+ coplanar {})", more.join(" ")).ok();
        }
        l
    };
    if tree.depth() > DRAWING_MAX_DEPTH {
        writeln!(s, "tree ({} nodes, preorder):", tree.nodes().len())?;
        writeln!(
            s,
            "  {:>8}  {:>6}  {:<12} {:<12} {:<12} eye",
            "node", "depth", "name", "front", "back"
        )?;
        for (id, n) in tree.nodes().iter().enumerate() {
            let child =
                |c: Option<usize>| c.map_or("-".to_string(), |c| tree.node_name(c).to_string());
            writeln!(
                s,
                "  {id:>8}  {:>6}  {:<12} {:<12} {:<12} {}",
                n.depth,
                label(id),
                child(n.front),
                child(n.back),
                sides[id].as_str()
            )?;
        }
        return Ok(());
    }
    writeln!(s, "tree (front / back children; eye side for this eye):")?;
    // (node, prefix for its children, the connector line for itself)
    let mut stack = vec![(root, String::new(), String::new())];
    while let Some((id, prefix, head)) = stack.pop() {
        writeln!(s, "  {head}{}   [{}]", label(id), side_word(sides[id]))?;
        let n = tree.node(id);
        let kids: Vec<(&str, usize)> = [("front", n.front), ("back", n.back)]
            .into_iter()
            .filter_map(|(w, c)| c.map(|c| (w, c)))
            .collect();
        for (k, &(word, c)) in kids.iter().enumerate().rev() {
            let last = k + 1 == kids.len();
            let head = format!("{prefix}{}{word}: ", if last { "`-- " } else { "|-- " });
            let next = format!("{prefix}{}", if last { "    " } else { "|   " });
            stack.push((c, next, head));
        }
    }
    Ok(())
}
