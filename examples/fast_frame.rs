//! Renders the 81,920-triangle Phong icosphere at 1024 x 1024 N times into a reused image and
//! prints the mean time per frame: a small binary to profile (`perf record -g`).
//!
//! `cargo run --release --example fast_frame -- [frames] [phong|gouraud|flat] [fresh]`
//! (`fresh`: a new image per frame, as `fast::render` makes, instead of a reused one).

#[path = "../tests/fast_support/mod.rs"]
mod fast_support;

use phong_oracle::fast::{self, FastOptions};
use phong_oracle::image_io::Image;
use phong_oracle::scene::Shading;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let frames: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(50);
    let sh = match args.next().as_deref() {
        Some("flat") => Shading::Flat,
        Some("gouraud") => Shading::Gouraud,
        _ => Shading::Phong,
    };
    let s = fast_support::sphere_scene(6, 1024, sh);
    let opts = FastOptions::default();
    let mut img = Image::new(0, 0, [0.0; 4]);
    fast::render_into(&s, &opts, &mut img).expect("render");
    let fresh = args.next().as_deref() == Some("fresh");
    let t = Instant::now();
    for _ in 0..frames {
        if fresh {
            img = fast::render(&s, &opts).expect("render");
        } else {
            fast::render_into(&s, &opts, &mut img).expect("render");
        }
    }
    let ms = t.elapsed().as_secs_f64() * 1e3 / frames as f64;
    println!(
        "{ms:.2} ms per frame ({frames} frames, {sh:?}, {} image)",
        if fresh { "fresh" } else { "reused" }
    );
}
