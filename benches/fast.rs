//! Fast-path speed, reported as ratios from one run (`cargo bench --bench fast`):
//! - the 81,920-triangle icosphere (smooth normals) at 1024 x 1024, one point light, Phong /
//!   Gouraud / flat shading, each with the specialised kernel and with the general one;
//! - the same into a reused image (`render_into`: no fresh 32 MiB of page faults per frame);
//! - Phong into a fresh and a reused f32 image (`render_into_f32`: half the bytes), and into a
//!   reused 8-bit image (`render_into_u8`: the linear PNG codes, a quarter of the f32 bytes);
//! - each mode into a reused image from a `fast::Prepared` scene (the sphere certified closed and
//!   star-shaped, so its hidden back faces are skipped), also with every back face set up rather
//!   than whole clusters of them skipped (`keep_clusters`), with every tile shaded by the general
//!   loop rather than the one made for its kind of tile (`mixed_tiles`), and the preparation
//!   itself;
//! - one thread vs all threads;
//! - a 5,120-triangle sphere at 1024 x 1024;
//! - fast vs reference on the 5,120-triangle sphere at 256 x 256 (the reference is slow at 1024);
//! - memory bandwidth: writing and copying a 32 MiB buffer (the f64 RGBA framebuffer size), the
//!   machine's limit for producing the output image; also written as the tiles write it, on
//!   every thread with streaming stores (`membw_stream_write_32MiB_all_threads`).
//!
//! The peer (pyrender on llvmpipe) is timed by `scripts/bench_pyrender.py` on the same scene.

#[path = "../tests/fast_support/mod.rs"]
mod fast_support;

use criterion::{Criterion, criterion_group, criterion_main};
use fast_support::sphere_scene;
use phong_oracle::fast::raster::fill_as_tiles;
use phong_oracle::fast::{self, FastOptions};
use phong_oracle::image_io::{Image, ImageF32, ImageU8};
use phong_oracle::reference::{RenderOptions, render::render as reference_render};
use phong_oracle::scene::Shading;
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("fast");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    let spec = FastOptions::default();
    let general = FastOptions {
        force_general: true,
        ..Default::default()
    };
    let one = FastOptions {
        threads: Some(1),
        ..Default::default()
    };
    for (name, sh) in [
        ("phong", Shading::Phong),
        ("gouraud", Shading::Gouraud),
        ("flat", Shading::Flat),
    ] {
        let s = sphere_scene(6, 1024, sh);
        g.bench_function(format!("ico81920_1024_{name}"), |b| {
            b.iter(|| black_box(fast::render(&s, &spec).unwrap()))
        });
        g.bench_function(format!("ico81920_1024_{name}_general_kernel"), |b| {
            b.iter(|| black_box(fast::render(&s, &general).unwrap()))
        });
        let mut img = Image::new(0, 0, [0.0; 4]);
        g.bench_function(format!("ico81920_1024_{name}_reused_image"), |b| {
            b.iter(|| fast::render_into(&s, &spec, black_box(&mut img)).unwrap())
        });
        let prepared = fast::Prepared::new(&s);
        g.bench_function(format!("ico81920_1024_{name}_reused_image_prepared"), |b| {
            b.iter(|| prepared.render_into(&spec, black_box(&mut img)).unwrap())
        });
        // Against `_prepared`: every back face set up (`keep_clusters`: what skipping whole
        // clusters of them saves), and every tile through the shading phase's general loop
        // (`mixed_tiles`: the speed-up of the loops made for tiles of one kind).
        let keep = FastOptions {
            keep_clusters: true,
            ..Default::default()
        };
        let mixed = FastOptions {
            mixed_tiles: true,
            ..Default::default()
        };
        for (suffix, o) in [("keep_clusters", &keep), ("mixed_tiles", &mixed)] {
            g.bench_function(
                format!("ico81920_1024_{name}_reused_image_prepared_{suffix}"),
                |b| b.iter(|| prepared.render_into(o, black_box(&mut img)).unwrap()),
            );
        }
    }
    let s = sphere_scene(6, 1024, Shading::Phong);
    g.bench_function("ico81920_prepare", |b| {
        b.iter(|| black_box(fast::Prepared::new(black_box(&s))))
    });
    g.bench_function("ico81920_1024_phong_f32_image", |b| {
        b.iter(|| {
            let mut img = ImageF32::new(0, 0, [0.0; 4]);
            fast::render_into_f32(&s, &spec, &mut img).unwrap();
            black_box(img)
        })
    });
    let mut img32 = ImageF32::new(0, 0, [0.0; 4]);
    g.bench_function("ico81920_1024_phong_f32_reused_image", |b| {
        b.iter(|| fast::render_into_f32(&s, &spec, black_box(&mut img32)).unwrap())
    });
    let mut img8 = ImageU8::new(0, 0, [0; 4]);
    g.bench_function("ico81920_1024_phong_u8_reused_image", |b| {
        b.iter(|| fast::render_into_u8(&s, &spec, black_box(&mut img8)).unwrap())
    });
    g.bench_function("ico81920_1024_phong_1_thread", |b| {
        b.iter(|| black_box(fast::render(&s, &one).unwrap()))
    });
    // Diffuse-only and grey variants of the Phong scene: the specialisations' speed-up.
    let mut diffuse = s.clone();
    diffuse.materials[0].ks = glam::DVec3::ZERO;
    g.bench_function("ico81920_1024_phong_diffuse_only", |b| {
        b.iter(|| black_box(fast::render(&diffuse, &spec).unwrap()))
    });
    g.bench_function("ico81920_1024_phong_diffuse_only_general_kernel", |b| {
        b.iter(|| black_box(fast::render(&diffuse, &general).unwrap()))
    });
    let mut grey = s.clone();
    for m in &mut grey.materials {
        m.ka = glam::DVec3::splat(m.ka.x);
        m.kd = glam::DVec3::splat(m.kd.x);
        m.ks = glam::DVec3::splat(m.ks.x);
    }
    grey.ambient = glam::DVec3::splat(grey.ambient.x);
    g.bench_function("ico81920_1024_phong_grey", |b| {
        b.iter(|| black_box(fast::render(&grey, &spec).unwrap()))
    });
    g.bench_function("ico81920_1024_phong_grey_general_kernel", |b| {
        b.iter(|| black_box(fast::render(&grey, &general).unwrap()))
    });
    // The prepared Phong frame with n = 32.5 for the sphere's n = 32: pow by exp2(n log2 x)
    // instead of repeated squaring (`fast::simd::int_exponent`), against
    // `ico81920_1024_phong_reused_image_prepared`: the integer exponent's speed-up.
    assert_eq!(fast::simd::int_exponent(s.materials[0].n as f32), Some(32));
    let mut fractional = s.clone();
    fractional.materials[0].n = 32.5;
    assert_eq!(fast::simd::int_exponent(32.5), None);
    let fractional = fast::Prepared::new(&fractional);
    let mut img = Image::new(0, 0, [0.0; 4]);
    g.bench_function("ico81920_1024_phong_reused_image_prepared_exp2_pow", |b| {
        b.iter(|| fractional.render_into(&spec, black_box(&mut img)).unwrap())
    });
    let small = sphere_scene(4, 1024, Shading::Phong);
    g.bench_function("ico5120_1024_phong", |b| {
        b.iter(|| black_box(fast::render(&small, &spec).unwrap()))
    });
    let s256 = sphere_scene(4, 256, Shading::Phong);
    g.bench_function("ico5120_256_phong_fast", |b| {
        b.iter(|| black_box(fast::render(&s256, &spec).unwrap()))
    });
    g.bench_function("ico5120_256_phong_reference", |b| {
        b.iter(|| black_box(reference_render(&s256, &RenderOptions::default())))
    });
    // Memory bandwidth on the framebuffer's size (1024 x 1024 x 32 bytes).
    let n = 1024 * 1024 * 4;
    let mut dst = vec![0.0f64; n];
    let src = vec![1.0f64; n];
    g.bench_function("membw_write_32MiB", |b| {
        b.iter(|| {
            dst.fill(black_box(0.5));
            black_box(&dst);
        })
    });
    // The same bytes as the tiles write them, through their own store loop: every thread,
    // streaming stores. This is the tighter of the two write limits (no read for ownership,
    // both cores' store paths). The figure is of a whole write only if every pixel is written:
    // checked on one untimed fill first (here, not after the benchmark, which a name filter may
    // skip).
    let mut pixels = vec![[0.0f64; 4]; n / 4];
    fill_as_tiles(&mut pixels, 1024, [0.5; 4]);
    assert!(
        pixels.iter().all(|p| *p == [0.5; 4]),
        "fill_as_tiles left pixels unwritten"
    );
    g.bench_function("membw_stream_write_32MiB_all_threads", |b| {
        b.iter(|| {
            fill_as_tiles(&mut pixels, 1024, black_box([0.5; 4]));
            black_box(&pixels);
        })
    });
    g.bench_function("membw_copy_32MiB", |b| {
        b.iter(|| {
            dst.copy_from_slice(black_box(&src));
            black_box(&dst);
        })
    });
    g.bench_function("membw_fresh_alloc_write_32MiB", |b| {
        b.iter(|| {
            let mut v = vec![0.0f64; n];
            v.fill(black_box(0.5));
            black_box(v)
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    // No plots: criterion's plotters backend panics without system fonts here.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
