//! Speed of grading: one 256 x 256 submission with full diagnosis, cold (every
//! single-mistake render made for it) and warm (the per-scene cache filled, as for every student
//! of a batch after the first), and a class of 100 students with `grade batch` (aim: under a
//! minute), reports and all.
//!
//!     cargo bench --bench grade

use criterion::{Criterion, criterion_group, criterion_main};
use phong_oracle::grade::batch;
use phong_oracle::grade::diagnosis::{Codes, SceneRenders};
use phong_oracle::grade::html::codes_png;
use phong_oracle::grade::image::{ImageThresholds, grade_image};
use phong_oracle::reference::{Deviation, Deviations};
use phong_oracle::scene::{Scene, load_scene};
use std::hint::black_box;
use std::path::{Path, PathBuf};

/// The class fixture's sphere scene at 256 x 256, written into `dir` (mesh path made absolute).
fn scene_file(dir: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("fixtures/class/scenes/sphere_floor.toml"))
        .unwrap()
        .replace("width = 96", "width = 256")
        .replace("height = 96", "height = 256")
        .replace(
            "\"../../scenes/icosphere.obj\"",
            &format!(
                "\"{}\"",
                root.join("fixtures/scenes/icosphere.obj").display()
            ),
        );
    let p = dir.join("sphere256.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn renders(scene: &Scene) -> SceneRenders {
    SceneRenders::new(scene.clone(), scene.render.encoding)
}

/// 100 students, cycling through correct work and a dozen different mistakes and pairs.
fn class(dir: &Path, scene: &Path) -> (PathBuf, PathBuf) {
    use Deviation::*;
    let s = load_scene(scene).unwrap();
    let rs = renders(&s);
    let kinds: Vec<Deviations> = [
        vec![],
        vec![LvInsteadOfRv],
        vec![SrgbMissing],
        vec![YFlipped],
        vec![ShadingFlat],
        vec![MissingAmbient],
        vec![NoDiffuseClamp],
        vec![ViewFromOrigin],
        vec![FlippedNormals],
        vec![MissingSpecular],
        vec![AmbientPerLight],
        vec![MissingAmbient, LvInsteadOfRv],
        vec![SrgbTwice, YFlipped],
    ]
    .into_iter()
    .map(|v| v.into_iter().collect())
    .collect();
    let subs = dir.join("submissions");
    for i in 0..100 {
        let d = subs.join(format!("student{i:03}"));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(
            d.join("sphere.png"),
            codes_png(&rs.codes(kinds[i % kinds.len()])),
        )
        .unwrap();
    }
    let a = dir.join("assignment.toml");
    std::fs::write(
        &a,
        format!(
            "[[task]]\nname = \"sphere\"\nkind = \"image\"\nscene = \"{}\"\nfile = \"sphere.png\"\npoints = 10\n",
            scene.display()
        ),
    )
    .unwrap();
    (a, subs)
}

fn bench(c: &mut Criterion) {
    let tmp = tempfile::tempdir().unwrap();
    let scene_path = scene_file(tmp.path());
    let scene = load_scene(&scene_path).unwrap();
    let enc = scene.render.encoding;
    let sub = renders(&scene)
        .codes(Deviations::from(Deviation::LvInsteadOfRv).with(Deviation::MissingAmbient))
        .decoded(enc);
    let th = ImageThresholds::default();

    let mut g = c.benchmark_group("grade_256x256");
    g.sample_size(10);
    g.bench_function("one_submission_cold_cache", |b| {
        b.iter(|| {
            let rs = renders(&scene);
            black_box(grade_image(&rs, black_box(&sub), &th, 10.0).unwrap())
        })
    });
    let warm = renders(&scene);
    grade_image(&warm, &sub, &th, 10.0).unwrap();
    g.bench_function("one_submission_warm_cache", |b| {
        b.iter(|| black_box(grade_image(&warm, black_box(&sub), &th, 10.0).unwrap()))
    });
    g.bench_function("diagnosis_only_warm", |b| {
        let codes = Codes::of_submission(&sub, enc);
        b.iter(|| black_box(warm.diagnose(black_box(&codes))))
    });
    g.finish();

    let (assignment, subs) = class(tmp.path(), &scene_path);
    let mut g = c.benchmark_group("grade_batch");
    g.sample_size(10);
    g.bench_function("class_of_100_256x256", |b| {
        b.iter(|| {
            let out = tempfile::tempdir().unwrap();
            let (a, tasks) = batch::prepare(&assignment).unwrap();
            black_box(batch::run(&a, &tasks, &subs, out.path(), false).unwrap())
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
