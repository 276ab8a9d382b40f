//! `bench --quick --json`: every pipeline row is present for every scene, with finite numbers.
//! (No timing assertions: the machine is shared and noisy; only the shape and sanity of the data.)

use std::process::Command;

#[test]
fn quick_json_has_every_pipeline_with_finite_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("plot.png");
    let out = Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
        .args([
            "bench",
            "--quick",
            "--json",
            "--no-flip",
            "--plot",
            plot.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let scenes: std::collections::BTreeSet<&str> =
        rows.iter().map(|r| r["scene"].as_str().unwrap()).collect();
    let pipelines: std::collections::BTreeSet<&str> = rows
        .iter()
        .map(|r| r["pipeline"].as_str().unwrap())
        .collect();
    assert!(scenes.len() >= 3, "{scenes:?}");
    assert!(v["stability"].as_array().is_some_and(|c| !c.is_empty()));
    // Every scene has every pipeline.
    for s in &scenes {
        for p in &pipelines {
            assert!(
                rows.iter().any(|r| r["scene"] == *s && r["pipeline"] == *p),
                "{s} lacks {p}"
            );
        }
    }
    for p in [
        "reference f64, 16 spp",
        "reference f64, 1 spp",
        "reference f64, 4 spp",
    ] {
        assert!(pipelines.contains(p), "missing pipeline {p}: {pipelines:?}");
    }
    for r in rows {
        let ms = r["median_ms"].as_f64().unwrap();
        assert!(ms.is_finite() && ms > 0.0, "{r}");
        for k in ["mean", "p99", "max"] {
            let e = r[k]
                .as_f64()
                .unwrap_or_else(|| panic!("{k} missing in {r}"));
            assert!(e.is_finite() && e >= 0.0, "{r}");
        }
        // Each pipeline's error is bounded by the image range (linear, clamped scenes).
        assert!(r["max"].as_f64().unwrap() <= 1.0, "{r}");
    }
    // The truth row has zero error and more samples give less error on every scene.
    for s in &scenes {
        let get = |p: &str| {
            rows.iter()
                .find(|r| r["scene"] == *s && r["pipeline"] == p)
                .unwrap()["mean"]
                .as_f64()
                .unwrap()
        };
        assert_eq!(get("reference f64, 16 spp"), 0.0);
        assert!(
            get("reference f64, 4 spp") < get("reference f64, 1 spp"),
            "{s}"
        );
    }
    let png = image::open(&plot).unwrap();
    assert!(png.width() > 100 && png.height() > 100);
}
