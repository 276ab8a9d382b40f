//! BSP speed and size: build time, fragment count and depth for an 80,000-triangle icosphere
//! (81,920 = 20 x 4^6, a convex mesh: a chain as deep as the mesh in any order) and a random
//! soup of 80,000 triangles (centres uniform in the unit cube, vertices within +-0.025 of them:
//! they interpenetrate wherever they meet), textbook and heuristic order; and traversal time per
//! eye position. Fragment counts and depths are printed once per tree before timing.
//! Run with `cargo bench --bench bsp`.

#[path = "../tests/bsp_support/mod.rs"]
mod bsp_support;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use phong_oracle::reference::bsp::{BuildOrder, InputPolygon, Tree};
use std::hint::black_box;
use std::time::Duration;

fn inputs() -> Vec<(&'static str, Vec<InputPolygon<DVec3>>)> {
    vec![
        (
            "icosphere_81920",
            bsp_support::named(bsp_support::icosphere(6)),
        ),
        (
            "soup_80000",
            bsp_support::named(bsp_support::soup(80_000, 0.05, 7)),
        ),
    ]
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("bsp_build");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(20));
    let inputs = inputs();
    for (name, input) in &inputs {
        for order in [BuildOrder::Textbook, BuildOrder::Heuristic] {
            let t = Tree::build(input, order);
            eprintln!(
                "{name} {order:?}: {} triangles -> {} fragments ({} splits), depth {}",
                input.len(),
                t.fragments().len(),
                t.splits(),
                t.depth()
            );
            g.bench_function(format!("{name}_{order:?}"), |b| {
                b.iter(|| black_box(Tree::build(black_box(input), order)))
            });
        }
    }
    g.finish();
    let mut g = c.benchmark_group("bsp_traverse");
    g.sample_size(20);
    for (name, input) in &inputs {
        for order in [BuildOrder::Textbook, BuildOrder::Heuristic] {
            let t = Tree::build(input, order);
            for (eye_name, eye) in [
                ("outside", DVec3::new(3.0, 2.0, 4.0)),
                ("inside", DVec3::new(0.1, 0.2, 0.3)),
            ] {
                g.bench_function(format!("{name}_{order:?}_{eye_name}"), |b| {
                    b.iter(|| black_box(t.order(black_box(eye))))
                });
            }
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
