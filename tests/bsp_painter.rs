//! What a BSP order must achieve, checked by casting rays against the fragments (independently
//! of any renderer):
//! - valid painter's order: along every ray, a fragment drawn later is never behind one drawn
//!   earlier, except where both hits lie within the plane thickness of the plane that ordered
//!   them (their lowest common ancestor node: the thick plane is exactly where the tree cannot
//!   tell the two apart) or the earlier hit is at the eye itself (clipped by any near plane), so
//!   the last fragment drawn over a sample is its nearest hit;
//! - no cracks: the fragments of a split polygon cover exactly the points of the polygon, except
//!   within the split rounding of their edges.

mod bsp_support;

use bsp_support::{
    Hit, Rng, edge_distance, hit, kappa, lca, named, node_of, parents, soup_strategy,
};
use glam::DVec3;
use phong_oracle::reference::bsp::{BuildOrder, Tree};
use phong_oracle::tolerance::{BSP_RAY_HIT_REL, BSP_SPLIT_POINT_REL};
use proptest::prelude::*;

struct Inversion {
    ray: (DVec3, DVec3),
    earlier: String,
    later: String,
    t_earlier: f64,
    t_later: f64,
    slack: f64,
    detail: String,
}

/// Casts `rays` from `eye` and returns the first unexcused inversion of the tree's order.
fn first_inversion(tree: &Tree<DVec3>, eye: DVec3, rays: &[DVec3]) -> Option<Inversion> {
    first_inversion_of(tree, &tree.order(eye), eye, rays, &mut 0)
}

/// The first unexcused inversion of `order` (a permutation of the tree's fragments) seen from
/// `eye` along `rays`.
/// `pairs` counts the (earlier, later) pairs of hits compared.
fn first_inversion_of(
    tree: &Tree<DVec3>,
    order: &[usize],
    eye: DVec3,
    rays: &[DVec3],
    pairs: &mut usize,
) -> Option<Inversion> {
    let mut rank = vec![0; tree.fragments().len()];
    for (i, &f) in order.iter().enumerate() {
        rank[f] = i;
    }
    let par = parents(tree);
    let at = node_of(tree);
    let s = tree.size();
    for &dir in rays {
        // Hits within the split rounding of a fragment's edge are edge samples: named, left out.
        let band = 4.0 * BSP_SPLIT_POINT_REL * s;
        let hits: Vec<(usize, Hit)> = (0..tree.fragments().len())
            .filter_map(|f| hit(tree.vertices(f), eye, dir).map(|h| (f, h)))
            .filter(|(_, h)| h.edge > band)
            .collect();
        for &(a, ha) in &hits {
            for &(b, hb) in &hits {
                // a drawn before b, but b farther along the ray?
                if rank[a] >= rank[b] {
                    continue;
                }
                *pairs += 1;
                if hb.t <= ha.t {
                    continue;
                }
                let c = lca(&par, |n| tree.node(n).depth, at[a], at[b]);
                let node = tree.node(c);
                let plane = node.plane;
                // The hit points' rounding: the ray-plane solve (tolerance::BSP_RAY_HIT_REL,
                // magnified by 1 / cos) times the hit triangle's conditioning kappa.
                let reach = BSP_RAY_HIT_REL * (s + eye.length());
                let round = reach * (ha.kappa / ha.cos + hb.kappa / hb.cos);
                let slack = node.thickness.max(tree.eye_thickness(eye)) + round;
                let near = |p: DVec3| plane.distance(p).abs() <= slack;
                if near(ha.point) && near(hb.point) {
                    continue; // a tie the thick plane cannot order: named, excused
                }
                if (hb.t - ha.t) * dir.length() <= round {
                    continue; // closer than the hits can be placed: a depth tie, named
                }
                if (ha.point - eye).length() <= slack {
                    // The eye lies on this fragment (an eye on a node's plane sees it edge-on
                    // everywhere else): a hit at the eye is clipped by any near plane.
                    continue;
                }
                return Some(Inversion {
                    ray: (eye, dir),
                    earlier: tree.fragment(a).name.clone(),
                    later: tree.fragment(b).name.clone(),
                    t_earlier: ha.t,
                    t_later: hb.t,
                    slack,
                    detail: format!(
                        "deciding node {} (eye {:?}, eye distance {:e}); hits at distances {:e} / {:e} from its plane; nodes {} / {}",
                        tree.node_name(c),
                        tree.eye_side(c, eye),
                        plane.distance(eye),
                        plane.distance(ha.point),
                        plane.distance(hb.point),
                        tree.node_name(at[a]),
                        tree.node_name(at[b]),
                    ) + &format!(
                        " plane t: {:?} / {:?}; kappas {} {}; earlier's vertices {:?}",
                        tree.source_plane(tree.fragment(a).source)
                            .map(|p| (p.offset - p.normal.dot(eye)) / p.normal.dot(dir)),
                        tree.source_plane(tree.fragment(b).source)
                            .map(|p| (p.offset - p.normal.dot(eye)) / p.normal.dot(dir)),
                        ha.kappa,
                        hb.kappa,
                        tree.vertices(a)
                    ) + &format!(
                        " later's vertices {:?} at distances {:?}; edge {:e} cos {:e}",
                        tree.vertices(b),
                        tree.vertices(b)
                            .iter()
                            .map(|p| plane.distance(*p))
                            .collect::<Vec<_>>(),
                        hb.edge,
                        hb.cos
                    ),
                });
            }
        }
    }
    None
}

/// Rays toward points spread over every input triangle (so most rays hit something), plus a few
/// random directions.
fn rays_toward(tris: &[[DVec3; 3]], eye: DVec3, rng: &mut Rng) -> Vec<DVec3> {
    let mut out = Vec::new();
    for t in tris {
        for _ in 0..6 {
            let (u, v) = (rng.f(), rng.f());
            let (u, v) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            out.push(t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v - eye);
        }
    }
    for _ in 0..16 {
        out.push(rng.v() - DVec3::splat(0.5));
    }
    out.retain(|d| d.length() > 0.0);
    out
}

fn check_painter(
    tris: Vec<[DVec3; 3]>,
    eye: DVec3,
    order: BuildOrder,
    seed: u64,
) -> Result<(), TestCaseError> {
    let tree = Tree::build(&named(tris.clone()), order);
    let rays = rays_toward(&tris, eye, &mut Rng(seed | 1));
    if let Some(i) = first_inversion(&tree, eye, &rays) {
        prop_assert!(
            false,
            "{} drawn before {} but nearer along ray {:?}: t {} vs {}, difference {:e}, tie slack {:e}; {}",
            i.earlier,
            i.later,
            i.ray,
            i.t_earlier,
            i.t_later,
            i.t_later - i.t_earlier,
            i.slack,
            i.detail
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn bsp_order_is_a_valid_painters_order(
        tris in soup_strategy(),
        eye in (-6.0f64..6.0, -6.0f64..6.0, -6.0f64..6.0),
        heuristic in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let order = if heuristic { BuildOrder::Heuristic } else { BuildOrder::Textbook };
        check_painter(tris, DVec3::new(eye.0, eye.1, eye.2), order, seed)?;
    }

    #[test]
    fn eye_on_grid_planes_takes_either_branch_safely(tris in soup_strategy(), e in (-3i32..=3, -3i32..=3, -3i32..=3), seed in any::<u64>()) {
        // Integer eyes lie exactly on many of the grid triangles' planes (the "on" branch).
        let eye = DVec3::new(e.0 as f64, e.1 as f64, e.2 as f64);
        check_painter(tris, eye, BuildOrder::Textbook, seed)?;
    }

    #[test]
    fn split_fragments_cover_their_source_exactly(tris in soup_strategy(), seed in any::<u64>()) {
        let input = named(tris);
        let tree = Tree::build(&input, BuildOrder::Textbook);
        let s = tree.size();
        let band = 4.0 * BSP_SPLIT_POINT_REL * s; // 4 levels of split rounding
        let mut rng = Rng(seed | 1);
        for (src, poly) in input.iter().enumerate() {
            let Some(plane) = tree.source_plane(src) else { continue };
            let frags: Vec<usize> = (0..tree.fragments().len()).filter(|&f| tree.fragment(f).source == src).collect();
            let v = &poly.vertices;
            // Fragment vertices lie on the source's plane (for triangles no thinner than the
            // plane thickness's derivation covers, aspect ratio <= 1024: a needle's computed
            // plane is itself tilted off its vertices) and inside it.
            let well_shaped = kappa(v) <= 1024.0;
            for &f in &frags {
                for &p in tree.vertices(f) {
                    prop_assert!(!well_shaped || plane.distance(p).abs() <= band + tree.thickness(), "fragment {} vertex off the source plane by {:e} (bound {:e})", tree.fragment(f).name, plane.distance(p), band + tree.thickness());
                    prop_assert!(edge_distance(v, plane.normal, p) >= -band);
                }
            }
            // sample points inside and around the source: covered by exactly one fragment where
            // the source covers them, by none elsewhere (away from every edge by the band)
            for _ in 0..64 {
                let (u, w) = (rng.f() * 1.4 - 0.2, rng.f() * 1.4 - 0.2);
                let p = v[0] + (v[1] - v[0]) * u + (v[2] - v[0]) * w;
                let inside = edge_distance(v, plane.normal, p);
                if inside.abs() <= band {
                    continue;
                }
                let mut count = 0;
                let mut near_edge = false;
                for &f in &frags {
                    let d = edge_distance(tree.vertices(f), plane.normal, p);
                    if d.abs() <= band {
                        near_edge = true;
                    } else if d > 0.0 {
                        count += 1;
                    }
                }
                if near_edge {
                    continue;
                }
                prop_assert_eq!(count, usize::from(inside > 0.0), "source {} point {:?}: {} fragments cover it", src, p, count);
            }
        }
    }
}

#[test]
fn interpenetrating_fixture_is_split_and_ordered_validly() {
    let scene = phong_oracle::scene::load_scene(std::path::Path::new(
        "fixtures/scenes/bsp_interpenetrating.toml",
    ))
    .expect("loads");
    let tree = Tree::from_scene(&scene, BuildOrder::Textbook);
    // As derived in the fixture's comment.
    assert_eq!(tree.splits(), 4);
    assert_eq!(tree.fragments().len(), 7);
    assert_eq!(tree.depth(), 3);
    assert_eq!(
        tree.order_names(scene.camera.eye).join(" "),
        "2bb 1b 2bf 0 2fb 1f 2ff"
    );
    let tris: Vec<[DVec3; 3]> = scene.triangles.iter().map(|t| t.p).collect();
    let rays = rays_toward(&tris, scene.camera.eye, &mut Rng(11));
    let mut pairs = 0;
    let order = tree.order(scene.camera.eye);
    assert!(first_inversion_of(&tree, &order, scene.camera.eye, &rays, &mut pairs).is_none());
    assert!(
        pairs > 20,
        "the rays must see overlapping fragments ({pairs} pairs)"
    );
}

#[test]
fn the_inversion_check_catches_a_wrong_order() {
    // The check must be able to fail: the order the tree gives the mirror eye (-eye, on the
    // other side of all three planes) is back to front for that viewer, front to back here.
    let scene = phong_oracle::scene::load_scene(std::path::Path::new(
        "fixtures/scenes/bsp_interpenetrating.toml",
    ))
    .expect("loads");
    let tree = Tree::from_scene(&scene, BuildOrder::Textbook);
    let eye = scene.camera.eye;
    let tris: Vec<[DVec3; 3]> = scene.triangles.iter().map(|t| t.p).collect();
    let rays = rays_toward(&tris, eye, &mut Rng(11));
    let wrong = tree.order(-eye);
    let inv = first_inversion_of(&tree, &wrong, eye, &rays, &mut 0)
        .expect("a front-to-back order must be caught");
    assert!(inv.t_later - inv.t_earlier > inv.slack);
    // And swapping just two overlapping fragments of the right order is caught too.
    let mut swapped = tree.order(eye);
    let last = swapped.len() - 1;
    swapped.swap(0, last);
    assert!(first_inversion_of(&tree, &swapped, eye, &rays, &mut 0).is_some());
}
