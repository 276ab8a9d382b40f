//! `phong-oracle report`: exit 0 and a page on the shipped fixtures; a deliberately broken
//! fixture makes it exit 1, and the summary and the page name the failing comparison and where.

use phong_oracle::image_io::{self, Image};
use phong_oracle::scene::Encoding;
use std::path::Path;
use std::process::Command;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

fn report(fixtures: &Path, out: &Path) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
        .args([
            "report",
            fixtures.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr),
    )
}

#[test]
fn shipped_fixtures_pass_and_a_broken_one_fails_where_it_is_broken() {
    let tmp = tempfile::tempdir().unwrap();
    let fixtures = tmp.path().join("fixtures");
    copy_dir(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures"),
        &fixtures,
    );

    let out = tmp.path().join("ok");
    let (code, text) = report(&fixtures, &out);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("0 failed"), "{text}");
    for kind in [
        "fixture",
        "fast",
        "mitsuba",
        "pyrender",
        "stability",
        "grading",
    ] {
        assert!(
            text.lines()
                .any(|l| l.starts_with("ok") && l.contains(kind)),
            "no {kind} line in\n{text}"
        );
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.matches("<img src=\"data:image/png;base64,").count() > 20,
        "images are embedded"
    );
    assert!(!html.contains("class=\"fail\">FAIL"));

    // Break one committed reference image: one pixel of grid_2x2 made brighter.
    let path = fixtures.join("reference/grid_2x2.exr");
    let mut img: Image = image_io::read(&path, Encoding::Linear).unwrap();
    let p = img.get(20, 30);
    img.set(20, 30, [p[0] + 0.25, p[1], p[2], p[3]]);
    image_io::write(&path, &img, Encoding::Linear).unwrap();
    let out = tmp.path().join("broken");
    let (code, text) = report(&fixtures, &out);
    assert_eq!(code, Some(1), "{text}");
    let line = text
        .lines()
        .find(|l| l.starts_with("FAIL"))
        .unwrap_or_else(|| panic!("no FAIL line in\n{text}"));
    assert!(
        line.contains("grid_2x2") && line.contains("fixture") && line.contains("(20, 30)"),
        "{line}"
    );
    assert_eq!(
        text.lines().filter(|l| l.starts_with("FAIL")).count(),
        1,
        "{text}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("FAIL") && html.contains("first at (20, 30)"),
        "the page names the failure and where"
    );
}
