//! BSP construction: the chunk shortcut changes nothing, deep trees need no call stack, and the
//! robustness cases (near-coplanar, vertex on the plane, degenerate input, names).

mod bsp_support;

use bsp_support::*;
use glam::{DVec2, DVec3};
use phong_oracle::reference::bsp::{BuildOrder, Point, Tree};
use proptest::prelude::*;

/// Everything observable about a tree, for equality checks.
fn fingerprint<P: Point>(t: &Tree<P>) -> Vec<String> {
    let mut v = vec![format!(
        "root {:?} depth {} splits {}",
        t.root(),
        t.depth(),
        t.splits()
    )];
    for (id, n) in t.nodes().iter().enumerate() {
        v.push(format!(
            "{id} {:?} {:?} {:?} {}",
            n.fragments, n.front, n.back, n.depth
        ));
    }
    for (id, f) in t.fragments().iter().enumerate() {
        v.push(format!("{id} {} {} {:?}", f.name, f.source, t.vertices(id)));
    }
    v
}

fn assert_same_tree<P: Point>(a: &Tree<P>, b: &Tree<P>) {
    let (fa, fb) = (fingerprint(a), fingerprint(b));
    assert_eq!(fa.len(), fb.len(), "node/fragment counts differ");
    for (x, y) in fa.iter().zip(&fb) {
        assert_eq!(x, y);
    }
}

/// Triangles biased toward the adversarial: coordinates on a small integer grid (exact
/// coplanarity, vertices exactly on other triangles' planes), repeated vertices (degenerate), and
/// copies offset by 1e-9 of the scene size (nearly coplanar).
fn adversarial_soup() -> impl Strategy<Value = Vec<[DVec3; 3]>> {
    let grid = (-3i32..=3).prop_map(f64::from);
    let coord = prop_oneof![3 => grid, 1 => -3.0f64..3.0];
    let pt = (coord.clone(), coord.clone(), coord).prop_map(|(x, y, z)| DVec3::new(x, y, z));
    let tri = prop_oneof![
        6 => [pt.clone(), pt.clone(), pt.clone()],
        1 => (pt.clone(), pt.clone()).prop_map(|(a, b)| [a, b, a]),
    ];
    (
        prop::collection::vec(tri, 1..40),
        prop::collection::vec(any::<u8>(), 0..6),
    )
        .prop_map(|(mut tris, dups)| {
            // Nearly coplanar copies: 1e-9 x S along the normal (S <= 3 sqrt 3 ~= 5.2).
            for d in dups {
                let t = tris[d as usize % tris.len()];
                if let Some(n) = (t[0] - t[2]).cross(t[1] - t[2]).try_normalize() {
                    let off = n * (1e-9 * 5.2);
                    tris.push(t.map(|p| p + off));
                }
            }
            tris
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn chunked_build_equals_naive_build(tris in adversarial_soup(), heuristic in any::<bool>()) {
        let order = if heuristic { BuildOrder::Heuristic } else { BuildOrder::Textbook };
        let input = named(tris);
        assert_same_tree(&Tree::build(&input, order), &Tree::build_naive(&input, order));
    }

    #[test]
    fn every_fragment_is_a_named_part_of_its_source(tris in adversarial_soup()) {
        let input = named(tris);
        let t = Tree::build(&input, BuildOrder::Textbook);
        // Each non-skipped source appears, through its fragments, exactly once per area unit.
        let mut area = vec![0.0; input.len()];
        for (id, f) in t.fragments().iter().enumerate() {
            let src = &input[f.source].name;
            let suffix = f.name.strip_prefix(src.as_str()).expect("name starts with its source's");
            prop_assert!(suffix.chars().all(|c| c == 'f' || c == 'b'), "name {}", f.name);
            prop_assert!(t.vertices(id).len() >= 3);
            area[f.source] += polygon_area(t.vertices(id));
        }
        for (i, p) in input.iter().enumerate() {
            let v = &p.vertices;
            prop_assert_eq!(t.skipped().contains(&i), (v[0] - v[2]).cross(v[1] - v[2]) == DVec3::ZERO);
            if t.skipped().contains(&i) {
                // Skipped exactly when the face normal's cross product
                // (docs/conventions.md#shading-modes) is zero (no face normal).
                let v = &p.vertices;
                prop_assert_eq!((v[0] - v[2]).cross(v[1] - v[2]), DVec3::ZERO);
                continue;
            }
            let want = polygon_area(&p.vertices);
            // Areas add up: fragments neither overlap nor leave gaps beyond the split rounding
            // (tolerance::BSP_SPLIT_POINT_REL x S per edge length, over perimeter <= 4 x 2S).
            let tol = phong_oracle::tolerance::BSP_SPLIT_POINT_REL * t.size() * 8.0 * t.size() * (1 + t.splits()) as f64;
            prop_assert!((area[i] - want).abs() <= tol,
                "source {i}: fragments' area {} vs {want}, difference {:e}, bound {tol:e}", area[i], (area[i] - want).abs());
        }
        // Order covers every fragment once.
        let mut order = t.order(DVec3::new(7.0, -5.0, 3.0));
        order.sort_unstable();
        prop_assert_eq!(order, (0..t.fragments().len()).collect::<Vec<_>>());
    }
}

fn polygon_area(v: &[DVec3]) -> f64 {
    let mut n = DVec3::ZERO;
    for i in 1..v.len() - 1 {
        n += (v[i] - v[0]).cross(v[i + 1] - v[0]);
    }
    n.length() / 2.0
}

#[test]
fn degenerate_polygons_are_skipped_and_counted() {
    let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let tris = vec![
        [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)],
        [p(1.0, 1.0, 1.0), p(1.0, 1.0, 1.0), p(2.0, 0.0, 1.0)], // repeated vertex
        [p(0.0, 0.0, 2.0), p(1.0, 0.0, 2.0), p(2.0, 0.0, 2.0)], // collinear
        [p(f64::NAN, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)], // not finite
        [p(5.0, 5.0, 5.0); 3],                                  // a point
        [p(0.0, 0.0, 1.0), p(1.0, 0.0, 1.0), p(0.0, 1.0, 1.0)],
    ];
    let t = Tree::build(&named(tris), BuildOrder::Textbook);
    assert_eq!(t.skipped(), &[1, 2, 3, 4]);
    assert_eq!(t.inputs(), 6);
    assert_eq!(t.fragments().len(), 2);
    assert_eq!(t.order_names(DVec3::new(0.0, 0.0, 5.0)), ["0", "5"]);
    let only_bad = Tree::build(&named(vec![[p(1.0, 1.0, 1.0); 3]]), BuildOrder::Heuristic);
    assert_eq!(
        (only_bad.root(), only_bad.depth(), only_bad.skipped()),
        (None, 0, &[0usize][..])
    );
    assert!(only_bad.order(DVec3::ZERO).is_empty());
    let empty = Tree::<DVec2>::build(&[], BuildOrder::Textbook);
    assert_eq!(empty.trace(DVec2::ZERO), Some(vec![]));
}

#[test]
fn exactly_coplanar_polygons_join_the_node_nearly_coplanar_ones_do_not() {
    let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    // A unit quad in z = 0 as two triangles, the same quad's first triangle facing down, and a
    // copy 1e-9 x S above (S = sqrt(2) here: the largest |x|, |y| are 1).
    let s = 2f64.sqrt();
    let h = 1e-9 * s;
    let tris = vec![
        [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(1.0, 1.0, 0.0)],
        [p(0.0, 0.0, 0.0), p(1.0, 1.0, 0.0), p(0.0, 1.0, 0.0)],
        [p(1.0, 0.0, 0.0), p(0.0, 0.0, 0.0), p(1.0, 1.0, 0.0)],
        [p(0.0, 0.0, h), p(1.0, 0.0, h), p(1.0, 1.0, h)],
    ];
    let t = Tree::build(&named(tris), BuildOrder::Textbook);
    assert!((t.size() - s).abs() <= 1e-15, "size {}", t.size());
    let root = t.node(0);
    let names: Vec<&str> = root
        .fragments
        .iter()
        .map(|&f| t.fragment(f).name.as_str())
        .collect();
    assert_eq!(
        names,
        ["0", "1", "2"],
        "coplanar (either facing) join the node in list order"
    );
    assert_eq!(
        root.front.map(|c| t.node_name(c)),
        Some("3"),
        "1e-9 S above is in front, not on"
    );
    assert_eq!(t.splits(), 0);
    // Eye above: the lifted copy is drawn last; below: first.
    assert_eq!(t.order_names(p(0.5, 0.5, 1.0)), ["0", "1", "2", "3"]);
    assert_eq!(t.order_names(p(0.5, 0.5, -1.0)), ["3", "0", "1", "2"]);
}

#[test]
fn vertex_exactly_on_the_plane_is_shared_not_split() {
    let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let tris = vec![
        // node: z = 0
        [p(-2.0, -2.0, 0.0), p(2.0, -2.0, 0.0), p(0.0, 2.0, 0.0)],
        // touches the plane with one vertex, otherwise above: front, no split
        [p(0.0, 0.0, 0.0), p(1.0, 0.0, 1.0), p(0.0, 1.0, 1.0)],
        // one vertex on, one above, one below: split through the on-vertex, which both parts keep
        [p(0.0, 0.0, 0.0), p(1.0, 0.0, 1.0), p(1.0, 0.0, -1.0)],
        // an edge in the plane, apex below: back
        [p(-1.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 0.0, -1.0)],
    ];
    let t = Tree::build(&named(tris), BuildOrder::Textbook);
    assert_eq!(t.splits(), 1);
    let by = |name: &str| {
        let f = t
            .fragments()
            .iter()
            .position(|f| f.name == name)
            .expect(name);
        t.vertices(f).to_vec()
    };
    assert_eq!(by("1").len(), 3);
    assert_eq!(
        by("2f"),
        vec![p(0.0, 0.0, 0.0), p(1.0, 0.0, 1.0), p(1.0, 0.0, 0.0)]
    );
    assert_eq!(
        by("2b"),
        vec![p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(1.0, 0.0, -1.0)]
    );
    let root = t.node(0);
    let front = t.node_name(root.front.expect("front"));
    let back = t.node_name(root.back.expect("back"));
    assert_eq!((front, back), ("1", "2b"));
}

#[test]
fn sliver_from_a_near_miss_split_is_kept_and_well_formed() {
    // The plane x = 1e-9 S cuts a triangle 1e-9 S from its vertex: a legitimate sliver (well
    // outside the thickness 9e-13 S), not merged away, and both parts keep the source's facing.
    let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let s = 3f64.sqrt(); // S for coordinates up to 1 in x, y, z
    let cut = 1e-9 * s;
    let tris = vec![
        [p(cut, 0.0, 0.0), p(cut, 1.0, 0.0), p(cut, 0.0, 1.0)], // plane x = cut, normal +x
        [p(0.0, 0.5, 0.5), p(1.0, -1.0, 0.2), p(1.0, 1.0, 0.2)],
    ];
    let t = Tree::build(&named(tris), BuildOrder::Textbook);
    assert_eq!(t.splits(), 1);
    let sliver = t
        .fragments()
        .iter()
        .position(|f| f.name == "1b")
        .expect("back part");
    let v = t.vertices(sliver);
    assert_eq!(v[0], p(0.0, 0.5, 0.5));
    let width = v.iter().map(|q| q.x).fold(0.0, f64::max);
    assert!(
        (width - cut).abs() <= phong_oracle::tolerance::BSP_SPLIT_POINT_REL * s,
        "sliver reaches x = {width:e}, expected {cut:e}"
    );
    let src = t.source_plane(1).expect("plane");
    let n = (v[0] - v[2]).cross(v[1] - v[2]);
    assert!(n.dot(src.normal) > 0.0, "sliver keeps the source's facing");
}

/// The convex paraboloid mesh: every triangle has all others behind or in front of it, so the
/// textbook tree is a chain exactly as deep as the mesh.
fn deep_chain(cols: usize, rows: usize, heuristic_too: bool) {
    let input = named(paraboloid(cols, rows));
    let n = input.len();
    let t = Tree::build(&input, BuildOrder::Textbook);
    assert_eq!(t.depth(), n, "a chain");
    assert_eq!(
        (t.splits(), t.fragments().len(), t.nodes().len()),
        (0, n, n)
    );
    // Traversal from below and above: each is the chain in one direction or the other.
    for eye in [DVec3::new(0.3, 0.3, -5.0), DVec3::new(0.3, 0.3, 5.0)] {
        let order = t.order(eye);
        assert_eq!(order.len(), n);
    }
    if heuristic_too {
        let h = Tree::build(&input, BuildOrder::Heuristic);
        assert_eq!(
            h.depth(),
            n,
            "no choice of splitter shortens a convex chain"
        );
    }
}

#[test]
fn deep_chain_of_10082_triangles_builds_and_traverses_without_recursion() {
    // 2 x 71 x 71 = 10,082 triangles, depth 10,082: deeper than recursion with a frame per level
    // of a few hundred bytes survives on a 2 MiB test thread.
    deep_chain(72, 72, true);
}

#[test]
#[ignore = "about 90 s in the test profile on a loaded 2-core machine (n^2-ish build); run with --ignored"]
fn deep_chain_of_100000_triangles() {
    // 2 x 250 x 200 = 100,000 triangles.
    deep_chain(251, 201, false);
}
