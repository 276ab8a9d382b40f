//! Speed of `compare::diff` on two 1024 x 1024 images: all metrics but FLIP (target well under
//! 100 ms), FLIP alone, and the edge-tolerance path on a shifted copy.
//!
//!     cargo bench --bench diff

use criterion::{Criterion, criterion_group, criterion_main};
use phong_oracle::compare::{DiffOptions, diff};
use phong_oracle::image_io::Image;
use std::hint::black_box;

const N: u32 = 1024;

/// A render-like image: covered disc with smooth shading on an uncovered background, plus a
/// deterministic per-pixel dither so that errors are spread (worst case for the percentiles).
fn image(seed: u64) -> Image {
    let mut img = Image::new(N, N, [0.0; 4]);
    let mut s = seed;
    for y in 0..N {
        for x in 0..N {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = (s >> 40) as f64 / (1u64 << 24) as f64 * 0.01;
            let (dx, dy) = (x as f64 - 512.0, y as f64 - 512.0);
            if dx * dx + dy * dy < 400.0 * 400.0 {
                let v = 0.2 + 0.6 * x as f64 / N as f64;
                img.set(x, y, [v + noise, 0.5 * v + noise, 0.3 + noise, 1.0]);
            }
        }
    }
    img
}

fn bench(c: &mut Criterion) {
    let a = image(1);
    let b = image(2);
    let mut g = c.benchmark_group("diff_1024x1024");
    g.sample_size(10);
    g.bench_function("all_metrics_but_flip", |bch| {
        bch.iter(|| diff(black_box(&a), black_box(&b), &DiffOptions::default()).unwrap())
    });
    let var = Image::new(N, N, [1e-4, 1e-4, 1e-4, 1.0]);
    let z = DiffOptions {
        variance: Some(var),
        ..DiffOptions::default()
    };
    g.bench_function("with_ztest", |bch| {
        bch.iter(|| diff(black_box(&a), black_box(&b), &z).unwrap())
    });
    let edge = DiffOptions {
        edge_tolerance: 1,
        ..DiffOptions::default()
    };
    g.bench_function("edge_tolerance_1", |bch| {
        bch.iter(|| diff(black_box(&a), black_box(&b), &edge).unwrap())
    });
    let flip = DiffOptions {
        compute_flip: true,
        ..DiffOptions::default()
    };
    g.bench_function("with_flip", |bch| {
        bch.iter(|| diff(black_box(&a), black_box(&b), &flip).unwrap())
    });
    g.finish();
}

// Plots off: criterion's plotters backend needs system fonts the CI images do not have.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
