//! The documentation is part of the product, so it is tested like code:
//! - no document or comment narrates how the project was developed (that is `git log`'s job);
//! - every relative markdown link, and every `docs/...` page and section cited in a document or a
//!   comment, exists;
//! - every command of the README's quick starts runs on the shipped fixtures with the exit code
//!   and the lines the README shows, and the README's library example is this file's;
//! - `docs/scene-format.md` documents exactly the keys the scene loader accepts;
//! - `docs/mistakes.md` documents every entry of the mistake catalogue, each with its picture.
//!
//! The pictures of `docs/mistakes/` are generated, never drawn by hand:
//! `cargo test --test docs -- --ignored generate_mistake_pictures`.

use phong_oracle::compare::{self, DiffOptions};
use phong_oracle::image_io::{self, Image};
use phong_oracle::reference::deviation::{Deviation, Deviations};
use phong_oracle::reference::render::{self, RenderOptions};
use phong_oracle::scene::{self, Encoding};
use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every file under `dir` (recursively), skipping build output, virtual environments, version
/// control and the tests' output folders.
fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            let skip = name.starts_with('.')
                || ["target", "out", "output", "node_modules", "__pycache__"]
                    .contains(&name.as_str());
            if !skip {
                walk(&p, out);
            }
        } else {
            out.push(p);
        }
    }
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root())
        .unwrap_or(p)
        .to_string_lossy()
        .replace('\\', "/")
}

/// The files the history check reads: every `*.md`, and `src/`, `tests/`, `benches/`,
/// `scripts/` (Rust, Python, shell, shaders).
fn checked_files() -> Vec<PathBuf> {
    let mut all = Vec::new();
    walk(&root(), &mut all);
    let text = [
        "rs", "md", "py", "sh", "glsl", "vert", "frag", "txt", "toml",
    ];
    all.into_iter()
        .filter(|p| {
            let r = rel(p);
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            ext == "md"
                || (["src/", "tests/", "benches/", "scripts/"]
                    .iter()
                    .any(|d| r.starts_with(d))
                    && text.contains(&ext))
        })
        .collect()
}

/// Files that other work still has to clear of history words; each is listed here by path so
/// that the exception is visible and can only shrink.
const HISTORY_PENDING: &[&str] = &[];

/// Whether `line` narrates development history: a numbered or relative work session, an issue
/// number, a commit's code (a hash followed by "'s code") or a first-person reading.
/// The phrases are assembled at run time so that this file does not match itself.
fn narrates_history(line: &str) -> bool {
    let l = line.to_lowercase();
    let session = concat!(" ", "session");
    let words = [
        "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth",
        "tenth", "this", "that", "earlier", "later", "last", "next", "previous",
    ];
    if words.iter().any(|w| l.contains(&format!("{w}{session}"))) {
        return true;
    }
    if l.contains(concat!("by my", " reading")) {
        return true;
    }
    let b = l.as_bytes();
    let issue = concat!("issue", " ");
    for (i, _) in l.match_indices(issue) {
        let boundary = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        let digit = b.get(i + issue.len()).is_some_and(|c| c.is_ascii_digit());
        if boundary && digit {
            return true;
        }
    }
    let code = concat!("s", " code");
    for (i, _) in l.match_indices(code) {
        if i >= 8 && l.is_char_boundary(i - 8) && l.is_char_boundary(i - 1) {
            let hash = &b[i - 8..i - 1];
            if hash.iter().all(|c| c.is_ascii_hexdigit()) {
                return true;
            }
        }
    }
    false
}

#[test]
fn history_matcher_catches_the_forms_it_names() {
    let s = concat!(" ", "session");
    for bad in [
        format!("as the seventh{s} found"),
        format!("This{s}: a new table"),
        format!("see {}5", concat!("issue", " ")),
        format!("against c4c65a5'{}", concat!("s", " code")),
        format!("the caller's wake-up, {}", concat!("by my", " reading")),
    ] {
        assert!(narrates_history(&bad), "not caught: {bad}");
    }
    for good in [
        "one session of a class",
        "tissue 5 is fine",
        "the user's code",
        "a session cookie",
    ] {
        assert!(!narrates_history(good), "caught: {good}");
    }
}

#[test]
fn no_document_or_comment_narrates_history() {
    let mut hits = Vec::new();
    for p in checked_files() {
        let r = rel(&p);
        if HISTORY_PENDING.contains(&r.as_str()) {
            continue;
        }
        let Ok(text) = fs::read_to_string(&p) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            if narrates_history(line) {
                hits.push(format!("{r}:{}: {}", i + 1, line.trim()));
            }
        }
    }
    assert!(
        hits.is_empty(),
        "development history belongs in git log, not in the files:\n{}",
        hits.join("\n")
    );
}

/// GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a markdown file's headings (with GitHub's `-1`, `-2` for repeats), outside
/// fenced code.
fn anchors(md: &str) -> BTreeSet<String> {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut out = BTreeSet::new();
    let mut fenced = false;
    for line in md.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let s = slug(line.trim_start_matches('#'));
        let n = seen.entry(s.clone()).or_insert(0);
        out.insert(if *n == 0 {
            s.clone()
        } else {
            format!("{s}-{n}")
        });
        *n += 1;
    }
    out
}

/// Markdown link targets `](target)` outside fenced code.
fn links(md: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (i, line) in md.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let mut rest = line;
        while let Some(k) = rest.find("](") {
            let after = &rest[k + 2..];
            let Some(end) = after.find(')') else { break };
            out.push((i + 1, after[..end].trim().to_string()));
            rest = &after[end..];
        }
    }
    out
}

/// Pages that other work adds to `docs/`; links to them are checked once they exist.
const PAGES_PENDING: &[&str] = &[];

/// Checks that `target` (a path relative to `base`, with an optional `#anchor`; an empty path
/// is the citing file `here`) exists.
fn check_target(base: &Path, here: &Path, target: &str, from: &str, problems: &mut Vec<String>) {
    let (path, anchor) = match target.split_once('#') {
        Some((p, a)) => (p, Some(a)),
        None => (target, None),
    };
    let abs = if path.is_empty() {
        here.to_path_buf()
    } else {
        base.join(path)
    };
    let shown = rel(&abs);
    let normalised = normalise(&shown);
    if PAGES_PENDING.contains(&normalised.as_str()) && !abs.exists() {
        return;
    }
    if !abs.exists() {
        problems.push(format!("{from}: `{target}`: no file {normalised}"));
        return;
    }
    let Some(a) = anchor.filter(|a| !a.is_empty()) else {
        return;
    };
    if abs.extension().is_some_and(|e| e == "md") && !anchors(&read(&abs)).contains(a) {
        problems.push(format!(
            "{from}: `{target}`: no section #{a} in {normalised}"
        ));
    }
}

/// `a/b/../c` -> `a/c`.
fn normalise(p: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for part in p.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            x => parts.push(x),
        }
    }
    parts.join("/")
}

/// A page of `docs/` (a path ending in `.md`, with an optional `#anchor`) cited in running text
/// or a comment.
fn docs_citations(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, _) in text.match_indices("docs/") {
        let b = text.as_bytes();
        if i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'/' || b[i - 1] == b'.') {
            continue;
        }
        let tail: String = text[i..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || "/._-#".contains(*c))
            .collect();
        let tail = tail.trim_end_matches(['.', '#']).to_string();
        let path = tail.split('#').next().unwrap_or("");
        if path.ends_with(".md") {
            out.push(tail);
        }
    }
    out
}

#[test]
fn links_and_cited_docs_sections_exist() {
    let mut problems = Vec::new();
    for p in checked_files() {
        let r = rel(&p);
        let Ok(text) = fs::read_to_string(&p) else {
            continue;
        };
        let base = p.parent().unwrap().to_path_buf();
        if r.ends_with(".md") {
            for (line, target) in links(&text) {
                let external = target.contains("://") || target.starts_with("mailto:");
                if external {
                    continue;
                }
                check_target(&base, &p, &target, &format!("{r}:{line}"), &mut problems);
            }
        }
        for cite in docs_citations(&text) {
            check_target(&root(), &p, &cite, &r, &mut problems);
        }
    }
    problems.sort();
    problems.dedup();
    assert!(
        problems.is_empty(),
        "broken links or citations:\n{}",
        problems.join("\n")
    );
}

#[test]
fn slugs_follow_github() {
    assert_eq!(
        slug(" Coverage and the top-left rule"),
        "coverage-and-the-top-left-rule"
    );
    assert_eq!(slug(" `grade image`"), "grade-image");
    assert_eq!(
        slug(" The tutorial's worked example"),
        "the-tutorials-worked-example"
    );
    assert_eq!(slug(" 2D BSP exercises"), "2d-bsp-exercises");
}

/// The exit code each README command must give (the README shows its output; this says whether
/// it passes). A command the README adds must be listed here.
const README_EXIT_CODES: &[(&str, i32)] = &[
    ("phong-oracle grade batch ", 0),
    (
        "phong-oracle grade image --scene fixtures/class/scenes/sphere_floor.toml fixtures/class/submissions/bob/",
        1,
    ),
    ("phong-oracle grade numbers ", 1),
    ("phong-oracle grade bsp ", 0),
    ("phong-oracle render ", 0),
    ("phong-oracle eval ", 0),
    ("phong-oracle diff ", 0),
    ("phong-oracle bench ", 0),
    ("phong-oracle check --cases 20 --out out/check-ok ", 0),
    ("phong-oracle check --cases 20 --out out/check-bug ", 1),
];

/// The `$ command` lines of the README's `console` blocks with the output lines shown after
/// each (`...` marks lines left out).
fn readme_commands() -> Vec<(String, Vec<String>)> {
    let readme = read(&root().join("README.md"));
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    let mut inside = false;
    for line in readme.lines() {
        if line.starts_with("```console") {
            inside = true;
        } else if line.starts_with("```") {
            inside = false;
        } else if inside {
            if let Some(cmd) = line.strip_prefix("$ ") {
                out.push((cmd.to_string(), Vec::new()));
            } else if line.trim() != "..." {
                let last = out
                    .last_mut()
                    .expect("a console block starts with a command");
                last.1.push(line.trim_end().to_string());
            }
        }
    }
    out
}

/// Splits a shell command line the way the README's commands are written: words, and double
/// quotes around a word with spaces.
fn shell_words(cmd: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut any = false;
    for c in cmd.chars() {
        match c {
            '"' => {
                quoted = !quoted;
                any = true;
            }
            ' ' if !quoted => {
                if any {
                    words.push(std::mem::take(&mut cur));
                    any = false;
                }
            }
            c => {
                cur.push(c);
                any = true;
            }
        }
    }
    if any {
        words.push(cur);
    }
    words
}

#[test]
fn readme_quick_starts_run_as_shown() {
    let commands = readme_commands();
    assert!(commands.len() >= 10, "{} commands found", commands.len());
    fs::create_dir_all(root().join("out")).unwrap();
    for (cmd, shown) in &commands {
        let words = shell_words(cmd);
        assert_eq!(words[0], "phong-oracle", "{cmd}");
        let expected = README_EXIT_CODES
            .iter()
            .find(|(prefix, _)| cmd.starts_with(prefix))
            .unwrap_or_else(|| panic!("list the exit code of `{cmd}` in README_EXIT_CODES"))
            .1;
        let o = Command::new(env!("CARGO_BIN_EXE_phong-oracle"))
            .args(&words[1..])
            .current_dir(root())
            .output()
            .unwrap();
        let printed = format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(
            o.status.code(),
            Some(expected),
            "`{cmd}` exited with {:?}, the README implies {expected}:\n{printed}",
            o.status.code()
        );
        // The shown lines appear in this order (each within one printed line).
        let lines: Vec<&str> = printed.lines().collect();
        let mut at = 0;
        for want in shown {
            match lines[at..].iter().position(|l| l.contains(want.as_str())) {
                Some(k) => at += k + 1,
                None => panic!(
                    "`{cmd}` did not print, in the README's order:\n{want}\n\nit printed:\n{printed}"
                ),
            }
        }
    }
}

// The README's library example, verbatim (the test below checks that the two agree).
fn check_my_image(scene_file: &Path, my_png: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let scene = scene::load_scene(scene_file)?;
    let expected = render::render(&scene, &RenderOptions::default());
    let mine = image_io::read(my_png, scene.render.encoding)?;
    let report = compare::diff(&expected, &mine, &DiffOptions::default())?;
    assert!(report.pass, "{} pixels differ", report.failed_pixels);
    Ok(())
}

#[test]
fn readme_library_example_is_this_one_and_runs() {
    let readme = read(&root().join("README.md"));
    let block = readme
        .split("```rust\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a rust block in the README");
    let this = read(&root().join("tests/docs.rs"));
    let squash = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let start = block
        .find("fn check_my_image")
        .expect("the example's function");
    assert!(
        squash(&this).contains(&squash(&block[start..])),
        "the README's library example differs from tests/docs.rs's check_my_image"
    );
    // A renderer that draws what the reference draws passes; the same image upside down fails.
    let scene_file = root().join("fixtures/scenes/tutorial7.toml");
    let scene = scene::load_scene(&scene_file).unwrap();
    let img = render::render(&scene, &RenderOptions::default());
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.png");
    image_io::write(&good, &img, scene.render.encoding).unwrap();
    check_my_image(&scene_file, &good).unwrap();
    let flipped = dir.path().join("flipped.png");
    image_io::write(&flipped, &img.flipped_y(), scene.render.encoding).unwrap();
    let caught = std::panic::catch_unwind(|| check_my_image(&scene_file, &flipped));
    assert!(caught.is_err(), "an upside-down image passed");
}

/// The keys the loader accepts, read from the serde structures of `src/scene/file.rs`: each
/// `pub field` of a `Raw*` table struct, under its `#[serde(rename = ...)]` when it has one.
fn loader_keys() -> BTreeSet<String> {
    let text = read(&root().join("src/scene/file.rs"));
    let tables = [
        ("RawCamera", "camera"),
        ("RawAmbient", "ambient"),
        ("RawLight", "light"),
        ("RawMaterial", "material"),
        ("RawObject", "object"),
        ("RawRender", "render"),
        ("RawSegment", "segment"),
    ];
    let mut keys = BTreeSet::new();
    let mut table: Option<&str> = None;
    let mut rename: Option<String> = None;
    for line in text.lines() {
        let t = line.trim();
        if let Some(name) = t
            .strip_prefix("pub(crate) struct ")
            .map(|r| r.trim_end_matches(" {"))
        {
            table = tables.iter().find(|(s, _)| *s == name).map(|(_, k)| *k);
            continue;
        }
        if t == "}" {
            table = None;
        }
        if let Some(r) = t.strip_prefix("#[serde(rename = \"") {
            rename = Some(r.split('"').next().unwrap().to_string());
            continue;
        }
        if let (Some(tab), Some(field)) = (table, t.strip_prefix("pub ")) {
            let field = field.split(':').next().unwrap().trim();
            let key = rename.take().unwrap_or_else(|| field.to_string());
            keys.insert(format!("{tab}.{key}"));
        }
    }
    keys
}

/// The keys listed in the first column of `docs/scene-format.md`'s key table.
fn documented_keys() -> BTreeSet<String> {
    let doc = read(&root().join("docs/scene-format.md"));
    let section = doc
        .split("## Keys")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("a Keys section");
    let mut keys = BTreeSet::new();
    for line in section.lines().filter(|l| l.starts_with("| `")) {
        let first = line.split('|').nth(1).unwrap();
        for part in first.split('`').skip(1).step_by(2) {
            keys.insert(part.to_string());
        }
    }
    keys
}

#[test]
fn scene_format_documents_exactly_the_loader_keys() {
    let accepted = loader_keys();
    let documented = documented_keys();
    assert!(
        accepted.len() >= 30,
        "read {} keys from file.rs",
        accepted.len()
    );
    let undocumented: Vec<_> = accepted.difference(&documented).collect();
    let unknown: Vec<_> = documented.difference(&accepted).collect();
    assert!(
        undocumented.is_empty() && unknown.is_empty(),
        "accepted but not in docs/scene-format.md: {undocumented:?}; documented but not accepted: {unknown:?}"
    );
}

#[test]
fn scene_format_example_loads() {
    let doc = read(&root().join("docs/scene-format.md"));
    let example = doc
        .split("```toml\n")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .unwrap();
    // The example names a mesh that only the reader has; without it the rest must load.
    let without_mesh = example.replace("[[object]]\nmesh = \"bunny.obj\"", "");
    let text = without_mesh
        .lines()
        .filter(|l| !l.starts_with("mesh ="))
        .collect::<Vec<_>>()
        .join("\n");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("example.toml");
    fs::write(&path, &text).unwrap();
    let s = scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(s.triangles.len(), 1);
}

#[test]
fn mistake_catalogue_is_documented_with_pictures() {
    let doc = read(&root().join("docs/mistakes.md"));
    for d in Deviation::ALL {
        let id = d.id();
        assert!(
            doc.contains(&format!("`{id}`")),
            "docs/mistakes.md lacks `{id}`"
        );
        let pic = format!("mistakes/{id}.png");
        assert!(doc.contains(&pic), "docs/mistakes.md shows no {pic}");
        assert!(
            root().join("docs").join(&pic).is_file(),
            "docs/{pic} is missing: cargo test --test docs -- --ignored generate_mistake_pictures"
        );
    }
}

/// The scene a mistake's picture is drawn on: the class's sphere on a floor (sRGB, R.V, Phong
/// sphere, Gouraud floor), where nearly every mistake shows, or the class's Blinn cube for the
/// one mistake that needs a Blinn scene.
fn picture_scene(d: Deviation) -> &'static str {
    match d {
        Deviation::PhongInsteadOfBlinn => "fixtures/class/scenes/cube_blinn.toml",
        _ => "fixtures/class/scenes/sphere_floor.toml",
    }
}

/// The linear values a student making `d` would write, as the scene's encoding decodes them:
/// renders for every mistake but the encoding ones, which transform the correct render.
fn mistaken(scene: &scene::Scene, d: Deviation) -> Image {
    let correct = render::render(scene, &RenderOptions::default());
    let transform = |f: fn(f64) -> f64| {
        let mut img = correct.clone();
        for p in &mut img.pixels {
            for c in &mut p[..3] {
                *c = f(c.clamp(0.0, 1.0));
            }
        }
        img
    };
    match (d, scene.render.encoding) {
        // Written as round(255 v) where round(255 srgb(v)) was expected: decoded with the sRGB
        // curve, the file holds srgb_decode(v).
        (Deviation::SrgbMissing, Encoding::Srgb) => transform(image_io::srgb_decode),
        (Deviation::SrgbTwice, Encoding::Srgb) => transform(image_io::srgb_encode),
        (Deviation::SrgbMissing | Deviation::SrgbTwice, Encoding::Linear) => correct,
        _ => render::render(
            scene,
            &RenderOptions {
                deviations: Deviations::from(d),
                ..RenderOptions::default()
            },
        ),
    }
}

/// Correct | mistaken, side by side with a 4-pixel gap.
fn side_by_side(a: &Image, b: &Image) -> Image {
    let gap = 4;
    let mut out = Image::new(2 * a.width + gap, a.height, [1.0, 1.0, 1.0, 1.0]);
    for y in 0..a.height {
        for x in 0..a.width {
            let opaque = |p: [f64; 4]| [p[0], p[1], p[2], 1.0];
            out.set(x, y, opaque(a.get(x, y)));
            out.set(a.width + gap + x, y, opaque(b.get(x, y)));
        }
    }
    out
}

#[test]
#[ignore = "writes docs/mistakes/*.png; run on purpose"]
fn generate_mistake_pictures() {
    let dir = root().join("docs/mistakes");
    fs::create_dir_all(&dir).unwrap();
    for &d in Deviation::ALL {
        let scene = scene::load_scene(&root().join(picture_scene(d))).unwrap();
        let correct = render::render(&scene, &RenderOptions::default());
        let wrong = mistaken(&scene, d);
        let path = dir.join(format!("{}.png", d.id()));
        image_io::write(
            &path,
            &side_by_side(&correct, &wrong),
            scene.render.encoding,
        )
        .unwrap();
        println!("{}", rel(&path));
    }
}
