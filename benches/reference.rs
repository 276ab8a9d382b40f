//! Reference renderer speed: the icosphere fixture at 512 x 512 with Phong shading, on one
//! thread and on all of them, and a 256 x 256 fixture (the size property tests and the fixture
//! test render). Run with `cargo bench --bench reference`.

use criterion::{Criterion, criterion_group, criterion_main};
use phong_oracle::reference::{RenderOptions, render};
use phong_oracle::scene::{Shading, load_scene};
use std::hint::black_box;
use std::path::Path;

fn scene(name: &str) -> phong_oracle::scene::Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/scenes")
        .join(name);
    load_scene(&p).expect("fixture scene")
}

fn bench(c: &mut Criterion) {
    let mut big = scene("icosphere.toml");
    big.camera.width = 512;
    big.camera.height = 512;
    let phong = RenderOptions {
        shading: Some(Shading::Phong),
        ..Default::default()
    };
    let mut g = c.benchmark_group("reference");
    g.sample_size(10);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    g.bench_function("icosphere_512_phong_1_thread", |b| {
        b.iter(|| one.install(|| black_box(render(&big, &phong))))
    });
    g.bench_function("icosphere_512_phong_all_threads", |b| {
        b.iter(|| black_box(render(&big, &phong)))
    });
    let fixture = scene("icosphere.toml");
    g.bench_function("icosphere_256_fixture", |b| {
        b.iter(|| black_box(render(&fixture, &RenderOptions::default())))
    });
    g.finish();
}

// No HTML plots: plotters needs system fonts, which CI machines may lack.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
