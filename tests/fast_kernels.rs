//! Exact tier for the fast path's own variants: each effect specialisation gives the general
//! (all-effects) kernel's image bit for bit; the AVX2 and portable builds give the same bits; any
//! thread count gives the same bits. Plus: the plan says what was skipped and why, and bad input
//! is an error, not a panic or a NaN.

mod fast_support;

use fast_support::*;
use glam::DVec3;
use phong_oracle::fast::{self, FastError, FastOptions, Isa};
use phong_oracle::scene::{Scene, Shading, Visibility};

fn sphere(material: &str, lights: &str, render: &str, shading: Shading) -> Scene {
    let s = scene(&format!(
        "[camera]\neye = [0.4, 0.3, 3]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\nfov_y_deg = 45\n\
         width = 96\nheight = 72\n[ambient]\nintensity = [0.1, 0.1, 0.1]\n{lights}\n\
         [[material]]\nname = \"m\"\n{material}\n[render]\n{render}\n\
         [[object]]\ntriangles = [[[0, 0, -100], [0, 0, -100], [0, 0, -100]]]\nmaterial = \"m\"\n"
    ));
    with_triangles(s, icosphere(3, DVec3::ZERO, 1.0, shading))
}

const POINT: &str =
    "[[light]]\nkind = \"point\"\nposition = [2, 3, 4]\nintensity = [0.8, 0.8, 0.8]\n";

/// (name, scene, what the specialised kernel must leave out) for every effect specialisation.
fn cases() -> Vec<(String, Scene)> {
    let mut v = Vec::new();
    for sh in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        let shading = format!("shading = \"{}\"", format!("{sh:?}").to_lowercase());
        let list: Vec<(&str, String, String, String)> = vec![
            (
                "diffuse only, grey",
                "ka = 0.2\nkd = 0.8".into(),
                POINT.into(),
                shading.clone(),
            ),
            (
                "coloured Phong specular",
                "ka = 0.2\nkd = 0.7\nks = 0.5\nn = 20\nalbedo = [1, 0.4, 0.2]".into(),
                POINT.into(),
                shading.clone(),
            ),
            (
                "grey Blinn specular",
                "ka = 0.2\nkd = 0.7\nks = 0.5\nn = 50".into(),
                POINT.into(),
                format!("{shading}\nspecular = \"blinn\""),
            ),
            (
                "attenuated, two lights, one dark",
                "ka = 0.2\nkd = 0.7\nks = 0.5\nn = 8\nalbedo = [0.3, 0.9, 0.5]".into(),
                format!(
                    "{POINT}attenuation = [0.5, 0.2, 0.1]\n[[light]]\nkind = \"directional\"\n\
                     direction = [0, -1, -1]\nintensity = [0, 0, 0]\n"
                ),
                shading.clone(),
            ),
            (
                "clamp that bites, two-sided",
                "ka = 1\nkd = 1\nks = 1\nn = 4".into(),
                format!(
                    "{POINT}[[light]]\nkind = \"directional\"\ndirection = [0, 0, -1]\nintensity = [1, 1, 1]\n"
                ),
                format!("{shading}\ntwo_sided = true"),
            ),
            (
                "ambient only",
                "ka = 0.6\nkd = 0.5\nks = 0.5".into(),
                String::new(),
                shading.clone(),
            ),
            (
                "no clamp, provoking vertex",
                "ka = 0.5\nkd = 0.9\nks = 0.9\nn = 3".into(),
                POINT.into(),
                format!("{shading}\nclamp = false\nflat_color = \"provoking_vertex\""),
            ),
        ];
        for (name, m, l, r) in list {
            v.push((format!("{name}, {sh:?}"), sphere(&m, &l, &r, sh)));
        }
    }
    v
}

#[test]
fn each_specialisation_gives_the_general_kernels_image_bit_for_bit() {
    let mut specialised = 0;
    for (name, s) in cases() {
        let opts = FastOptions::default();
        let general = FastOptions {
            force_general: true,
            ..Default::default()
        };
        let plan = fast::plan(&s, &opts);
        if plan.kernel != fast::plan(&s, &general).kernel {
            specialised += 1;
        }
        let a = fast::render(&s, &general).unwrap();
        let b = fast::render(&s, &opts).unwrap();
        assert!(
            a.pixels.iter().any(|p| p[3] == 1.0),
            "{name}: nothing drawn"
        );
        same_bits(&a, &b).unwrap_or_else(|e| panic!("{name} ({}): {e}", plan.kernel.describe()));
    }
    // Not vacuous: most cases do run a kernel other than the general one.
    assert!(
        specialised >= 12,
        "only {specialised} cases ran a specialised kernel"
    );
}

/// A sphere of four regions: Phong with material 0 (lower left), Phong with material 1 (lower
/// right), Gouraud (top) and flat (a band at the bottom). At 160 x 160 (nine tiles) most tiles
/// hold a mix; at least one holds Phong triangles of material 1 alone, where the Phong loop's
/// material matters (a Phong loop that shaded with material 0 failed on this scene, while the
/// one-material `cases()` cannot show it).
fn regions_scene() -> Scene {
    let mut s = sphere_scene(4, 160, Shading::Phong);
    let mut m = s.materials[0].clone();
    m.name = "second".into();
    m.kd = DVec3::new(0.2, 0.6, 0.9);
    m.ks = DVec3::splat(0.8);
    m.n = 7.0;
    s.materials.push(m);
    for t in &mut s.triangles {
        let c = (t.p[0] + t.p[1] + t.p[2]) / 3.0;
        t.material = usize::from(c.x > 0.2);
        t.shading = if c.y > 0.3 {
            Shading::Gouraud
        } else if c.y < -0.7 {
            Shading::Flat
        } else {
            Shading::Phong
        };
        // Phong triangles without vertex normals (zero length; docs/conventions.md#shading-modes):
        // every sample takes the face normal, in the Phong loop as in the general one.
        if t.shading == Shading::Phong && c.x < -0.4 {
            t.n = [DVec3::ZERO; 3];
        }
    }
    s
}

#[test]
fn each_tile_loop_gives_the_general_loops_image_bit_for_bit() {
    // The shading phase takes a loop made for the tile when all its triangles are Phong-shaded
    // with one material, or all Gouraud-shaded; `mixed_tiles` sends every tile through the
    // general loop. In `cases()` each scene has one material and one shading mode, so every
    // tile that holds a triangle takes the Phong loop (the Phong scenes) or the Gouraud loop
    // (the Gouraud scenes); the flat scenes take the general loop either way.
    let mixed = FastOptions {
        mixed_tiles: true,
        ..Default::default()
    };
    let opts = FastOptions::default();
    for (name, s) in cases() {
        let a = fast::render(&s, &mixed).unwrap();
        let b = fast::render(&s, &opts).unwrap();
        same_bits(&a, &b).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    // Mixed tiles and a Phong tile of the second material in one frame; also four samples per
    // pixel (the loops run once per sample pass), and frames of a prepared scene (front faces
    // first, hidden back faces skipped).
    let mut s = regions_scene();
    for spp in [1, 4] {
        s.render.samples_per_pixel = spp;
        let a = fast::render(&s, &mixed).unwrap();
        same_bits(&a, &fast::render(&s, &opts).unwrap())
            .unwrap_or_else(|e| panic!("{spp} spp: {e}"));
        let p = fast::Prepared::new(&s);
        same_bits(&p.render(&mixed).unwrap(), &p.render(&opts).unwrap())
            .unwrap_or_else(|e| panic!("prepared, {spp} spp: {e}"));
    }
    // Not vacuous: the second material shows in the image, so shading its tiles with the first
    // would be seen.
    let mut one = regions_scene();
    for t in &mut one.triangles {
        t.material = 0;
    }
    let a = fast::render(&regions_scene(), &opts).unwrap();
    assert!(same_bits(&a, &fast::render(&one, &opts).unwrap()).is_err());
}

#[test]
fn the_plan_names_what_is_skipped_and_why() {
    let s = sphere(
        "ka = 0.2\nkd = 0.8",
        POINT,
        "shading = \"phong\"",
        Shading::Phong,
    );
    let p = fast::plan(&s, &FastOptions::default());
    let text = p.to_string();
    assert_eq!(p.kernel.spec, 0, "diffuse-only: no specular kernel");
    assert!(!p.kernel.rgb, "grey scene: one channel");
    for want in [
        "skipped specular",
        "R, V and pow never computed",
        "skipped colour",
        "one channel",
    ] {
        assert!(text.contains(want), "plan lacks {want:?}:\n{text}");
    }
    let s = sphere(
        "ka = 0.2\nkd = 0.7\nks = 0.5\nn = 8\nalbedo = [1, 0.5, 0.5]",
        &format!("{POINT}attenuation = [1, 0.5, 0]"),
        "shading = \"phong\"\nspecular = \"blinn\"",
        Shading::Phong,
    );
    let p = fast::plan(&s, &FastOptions::default());
    assert_eq!((p.kernel.spec, p.kernel.rgb, p.kernel.att), (2, true, true));
    assert!(p.to_string().contains("used    attenuation"));
}

#[test]
fn avx2_and_portable_builds_give_the_same_bits() {
    if Isa::detect() != Isa::Avx2 {
        eprintln!("no AVX2 on this CPU: only the portable build exists");
        return;
    }
    for (name, s) in cases().into_iter().step_by(3) {
        let a = fast::render(
            &s,
            &FastOptions {
                isa: Some(Isa::Avx2),
                ..Default::default()
            },
        )
        .unwrap();
        let b = fast::render(
            &s,
            &FastOptions {
                isa: Some(Isa::Portable),
                ..Default::default()
            },
        )
        .unwrap();
        same_bits(&a, &b).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn any_thread_count_gives_the_same_bits() {
    let mut s = sphere_scene(4, 200, Shading::Phong);
    s.camera.height = 150;
    s.render.samples_per_pixel = 4;
    let one = fast::render(
        &s,
        &FastOptions {
            threads: Some(1),
            ..Default::default()
        },
    )
    .unwrap();
    for n in [2, 3, 7] {
        let many = fast::render(
            &s,
            &FastOptions {
                threads: Some(n),
                ..Default::default()
            },
        )
        .unwrap();
        same_bits(&one, &many).unwrap_or_else(|e| panic!("{n} threads: {e}"));
    }
    let bsp = FastOptions {
        visibility: Some(Visibility::Bsp),
        ..Default::default()
    };
    let a = fast::render(
        &s,
        &FastOptions {
            threads: Some(1),
            ..bsp.clone()
        },
    )
    .unwrap();
    let b = fast::render(
        &s,
        &FastOptions {
            threads: Some(3),
            ..bsp
        },
    )
    .unwrap();
    same_bits(&a, &b).unwrap();
}

#[test]
fn the_bit_identity_check_fails_on_a_deliberately_wrong_image() {
    let s = sphere(
        "ka = 0.2\nkd = 0.8",
        POINT,
        "shading = \"phong\"",
        Shading::Phong,
    );
    let a = fast::render(&s, &FastOptions::default()).unwrap();
    let mut b = a.clone();
    let i = b.pixels.iter().position(|p| p[3] == 1.0).unwrap();
    b.pixels[i][0] = f64::from_bits(b.pixels[i][0].to_bits() + 1); // one ulp
    assert!(same_bits(&a, &b).is_err());
    // A kernel that drops the ambient term is caught: render the scene without ambient.
    let mut no_amb = s.clone();
    no_amb.ambient = DVec3::ZERO;
    let c = fast::render(&no_amb, &FastOptions::default()).unwrap();
    assert!(same_bits(&a, &c).is_err());
}

#[test]
fn bad_input_is_an_error_not_a_panic_or_a_nan() {
    let s = sphere(
        "ka = 0.2\nkd = 0.8",
        POINT,
        "shading = \"phong\"",
        Shading::Phong,
    );
    let e = fast::render(
        &s,
        &FastOptions {
            spp: Some(3),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(e, FastError::Spp(3));
    // Geometry far beyond f32's comfortable range: a clear error naming the file.
    let mut far = s.clone();
    far.triangles[0].p[0] = DVec3::new(1e30, 0.0, 0.0);
    let e = fast::render(&far, &FastOptions::default()).unwrap_err();
    assert!(matches!(e, FastError::OutOfRange { .. }), "{e}");
    assert!(e.to_string().contains("test.toml"), "{e}");
    // The vertices are checked in the frame's first pass: the error names the farthest
    // distance (the vertex's, 1e30 less an eye coordinate below 10), under either visibility,
    // and an image rendered into is left as it was. A far light is the same error.
    let eye_x = far.camera.eye.x;
    let distance = (1e30 - eye_x).abs();
    let mut bsp = far.clone();
    bsp.render.visibility = Visibility::Bsp;
    let mut far_light = s.clone();
    if let phong_oracle::scene::Light::Point { position, .. } = &mut far_light.lights[0] {
        *position = DVec3::new(0.0, 1e30, 0.0);
    }
    for scene in [&far, &bsp, &far_light] {
        let mut img = phong_oracle::image_io::Image::new(3, 2, [0.25; 4]);
        let e = fast::render_into(scene, &FastOptions::default(), &mut img).unwrap_err();
        let FastError::OutOfRange { distance: d, .. } = e else {
            panic!("{e}")
        };
        let want = if std::ptr::eq(scene, &far_light) {
            (1e30 - far_light.camera.eye.y).abs()
        } else {
            distance
        };
        assert_eq!(d, want);
        assert_eq!((img.width, img.height), (3, 2));
        assert!(img.pixels.iter().all(|p| *p == [0.25; 4]));
    }
    // Unclamped light beyond f32's range (two lights of 3e38, fine in f64): an error naming
    // the first pixel whose value overflowed, never an image holding infinities.
    let mut huge = s.clone();
    huge.render.clamp = false;
    huge.ambient = DVec3::ZERO;
    let l = huge.lights[0];
    huge.lights = vec![l, l];
    for l in &mut huge.lights {
        if let phong_oracle::scene::Light::Point { intensity, .. } = l {
            *intensity = DVec3::splat(3e38);
        }
    }
    let e = fast::render(&huge, &FastOptions::default()).unwrap_err();
    let FastError::NonFinite { x, y, .. } = e else {
        panic!("expected a non-finite error, got {e}");
    };
    // The f64 reference's image says where f32 must overflow. The fast path's values differ
    // from it by at most tolerance::fast_phong_abs, a few hundred f32 ulps of Kd Ii here
    // (35 u (kappa + 1) per dot, kappa < 2 for this light), so a factor of two decides: the
    // reported pixel holds more than f32::MAX / 2, and no pixel before it in row-major order
    // holds more than 2 f32::MAX (that one would have overflowed first).
    let truth =
        phong_oracle::reference::render(&huge, &phong_oracle::reference::RenderOptions::default());
    let w = huge.camera.width as usize;
    let at = y as usize * w + x as usize;
    let big = f32::MAX as f64;
    assert!(
        truth.pixels[at][0] > big / 2.0,
        "{e}: reference {:?}",
        truth.pixels[at]
    );
    if let Some(i) = truth.pixels[..at].iter().position(|p| p[0] > 2.0 * big) {
        panic!("{e}: pixel ({}, {}) overflows earlier", i % w, i / w);
    }
    assert!(e.to_string().contains("--renderer reference"), "{e}");
    // The same overflow in vertex-shaded colours (flat, Gouraud) is found too: the image write
    // searches for the pixel only when the shading phase saw a non-finite colour. Against the
    // reference in the same mode, by the argument above: no earlier pixel exceeds 2 f32::MAX
    // there, and the reported one is covered. A flat pixel's colour is its triangle's one value,
    // so it also exceeds f32::MAX / 2; a Gouraud pixel need not (a vertex colour overflowed, and
    // every pixel interpolated from it is non-finite, however far from that vertex).
    for mode in [Shading::Flat, Shading::Gouraud] {
        let opts = FastOptions {
            shading: Some(mode),
            ..FastOptions::default()
        };
        let e = fast::render(&huge, &opts).unwrap_err();
        let FastError::NonFinite { x, y, .. } = e else {
            panic!("{mode:?}: expected a non-finite error, got {e}");
        };
        let truth = phong_oracle::reference::render(
            &huge,
            &phong_oracle::reference::RenderOptions {
                shading: Some(mode),
                ..Default::default()
            },
        );
        let at = y as usize * w + x as usize;
        assert!(
            truth.pixels[at][3] > 0.0,
            "{mode:?}: {e} is a background pixel"
        );
        if mode == Shading::Flat {
            assert!(
                truth.pixels[at][0] > big / 2.0,
                "{mode:?}: {e}: {:?}",
                truth.pixels[at]
            );
        }
        if let Some(i) = truth.pixels[..at].iter().position(|p| p[0] > 2.0 * big) {
            panic!(
                "{mode:?}: {e}: pixel ({}, {}) overflows earlier",
                i % w,
                i / w
            );
        }
    }
    // A background beyond f32's range (finite in f64, so the scene is valid): the first
    // background pixel, (0, 0) here, is reported; it is not a shaded colour, so this is the
    // image write's own check of the background.
    assert_eq!(truth.pixels[0][3], 0.0, "pixel (0, 0) is background");
    let mut bright = s.clone();
    bright.render.background = DVec3::splat(1e39);
    let e = fast::render(&bright, &FastOptions::default()).unwrap_err();
    assert!(
        matches!(e, FastError::NonFinite { x: 0, y: 0, .. }),
        "expected a non-finite error at (0, 0), got {e}"
    );
    // Degenerate lights (at a vertex, or kc = kl = kq = 0) are data: finite images.
    let mut odd = sphere(
        "ka = 0.2\nkd = 0.7\nks = 0.5\nn = 0",
        "[[light]]\nkind = \"point\"\nposition = [0, 0, 1]\nintensity = [1, 1, 1]\nattenuation = [0, 0, 1]\n",
        "shading = \"phong\"\ntwo_sided = true",
        Shading::Phong,
    );
    odd.triangles[0].n = [DVec3::ZERO; 3];
    // The light exactly at a vertex: d = 0 there, and kq d^2 = 0 divides by zero.
    let at = odd.triangles[5].p[1];
    if let phong_oracle::scene::Light::Point { position, .. } = &mut odd.lights[0] {
        *position = at;
    }
    for sh in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        let img = fast::render(
            &odd,
            &FastOptions {
                shading: Some(sh),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(img.pixels.iter().flatten().all(|v| v.is_finite()));
    }
}

/// The fast path keeps a frame's working memory (sources, setup chunks) for the next frame:
/// a frame after a larger and a smaller scene, in both visibility modes, is the same bits as
/// the first frame of that scene, so nothing of an earlier frame is carried over.
#[test]
fn frames_reuse_working_memory_without_carrying_anything_over() {
    let big = sphere_scene(4, 96, Shading::Phong);
    let mut small = sphere_scene(2, 64, Shading::Gouraud);
    small.camera.eye += DVec3::new(0.3, 0.0, 0.0);
    let mut bsp = sphere_scene(3, 80, Shading::Flat);
    bsp.render.visibility = Visibility::Bsp;
    let opts = FastOptions::default();
    let first = fast::render(&small, &opts).unwrap();
    let mut img = phong_oracle::image_io::Image::new(0, 0, [0.0; 4]);
    for s in [&big, &bsp, &small, &big, &small] {
        fast::render_into(s, &opts, &mut img).unwrap();
    }
    same_bits(&first, &img).unwrap();
    // The check can fail: the same scene seen from a little further is another image of the
    // same size. (Not clearing the setup triangles of a reused chunk fails this test.)
    let mut moved = small.clone();
    moved.camera.eye += DVec3::new(0.0, 0.0, 0.01);
    assert!(same_bits(&first, &fast::render(&moved, &opts).unwrap()).is_err());
}

#[test]
fn an_f32_images_rows_hold_each_channel_in_its_place() {
    // The f32 image's row loop (eight pixels at a time on AVX2, then the rest one at a time)
    // must put each channel and the background where the f64 image has them. A coloured
    // background and a sphere that reaches the image's edges, so that covered and background
    // pixels fall both in the 8-pixel groups and in the rest: 61 pixels wide is one tile of
    // 7 groups and 5 left over, 67 two tiles, the second 3 pixels wide (no group at all).
    let opts = FastOptions::default();
    let mut img = phong_oracle::image_io::ImageF32::new(0, 0, [0.0; 4]);
    for size in [61, 67] {
        let mut s = sphere_scene(3, size, Shading::Phong);
        s.camera.eye = DVec3::new(0.0, 0.0, 2.2);
        s.render.background = DVec3::new(0.2, 0.4, 0.6);
        let want = fast::render(&s, &opts).unwrap();
        let (w, h) = (want.width as usize, want.height as usize);
        let at = |x: usize, y: usize| want.pixels[y * w + x];
        // The scene does what the comment says: the last 3 columns hold covered pixels (the
        // middle row) and background ones (the corners); so do the first 8.
        for x in [0, w - 3, w - 1] {
            assert_eq!(at(x, h / 2)[3], 1.0, "{size}: ({x}, middle) is covered");
            assert_eq!(at(x, 0)[3], 0.0, "{size}: ({x}, 0) is background");
        }
        fast::render_into_f32(&s, &opts, &mut img).unwrap();
        same_bits(&want, &img.to_image()).unwrap_or_else(|e| panic!("{size}: {e}"));
    }
}

/// A scene whose unclamped colours exceed f32's range: two point lights of intensity 3e38.
fn beyond_f32_scene() -> Scene {
    let mut huge = sphere_scene(2, 40, Shading::Phong);
    huge.render.clamp = false;
    for l in &mut huge.lights {
        if let phong_oracle::scene::Light::Point { intensity, .. } = l {
            *intensity = DVec3::splat(3e38);
        }
    }
    let l = huge.lights[0];
    huge.lights.push(l);
    huge
}

#[test]
fn an_8bit_image_holds_the_png_codes_of_the_f64_image() {
    // `render_into_u8` gives, pixel for pixel, the codes that a PNG of the f64 image holds with
    // the linear encoding (`ImageU8::from_image`): on AVX2 (eight pixels at a time, then the rest)
    // and portable code, for every effect set, one sample and nine, a coloured background, and
    // images 61 and 67 pixels wide (rows not a multiple of 8 long; 67 leaves a tile 3 wide).
    use phong_oracle::image_io::ImageU8;
    let mut scenes = cases();
    for size in [61, 67] {
        let mut s = sphere_scene(3, size, Shading::Phong);
        s.camera.eye = DVec3::new(0.0, 0.0, 2.2);
        s.render.background = DVec3::new(0.2, 0.4, 0.6);
        scenes.push((format!("sphere {size} wide"), s));
    }
    let mut s = sphere_scene(3, 70, Shading::Phong);
    s.render.samples_per_pixel = 9;
    scenes.push(("nine samples".into(), s));
    // A background beyond [0, 1] in both directions: clamped like every other value.
    let mut s = sphere_scene(2, 40, Shading::Gouraud);
    s.render.background = DVec3::new(-0.5, 1.5, 0.5);
    scenes.push(("background out of range".into(), s));
    let mut img = ImageU8::new(0, 0, [0; 4]);
    let mut distinct = std::collections::BTreeSet::new();
    let mut truncated_differ = 0;
    for isa in isas() {
        let opts = FastOptions {
            isa: Some(isa),
            ..Default::default()
        };
        for (name, s) in &scenes {
            let want = fast::render(s, &opts).unwrap();
            fast::render_into_u8(s, &opts, &mut img).unwrap();
            let codes = ImageU8::from_image(&want);
            assert_eq!((img.width, img.height), (codes.width, codes.height));
            if let Some(i) = (0..codes.pixels.len()).find(|&i| img.pixels[i] != codes.pixels[i]) {
                panic!(
                    "{name} ({isa:?}): pixel {i} is {:?}, a PNG of the f64 image holds {:?} (from {:?})",
                    img.pixels[i], codes.pixels[i], want.pixels[i]
                );
            }
            distinct.extend(img.pixels.iter().map(|p| p[0]));
            // The check can fail: truncating 255 v instead of rounding it gives other codes.
            truncated_differ += want
                .pixels
                .iter()
                .zip(&img.pixels)
                .filter(|(p, q)| p.map(|c| (255.0 * c.clamp(0.0, 1.0)).floor() as u8) != **q)
                .count();
        }
    }
    // The shipped scenes give tens of thousands of such pixels over both builds. The bound only
    // asks that the comparison sees the rounding rule at all, with room for scenes to change.
    assert!(truncated_differ > 1000, "{truncated_differ} pixels");
    // The scenes reach most codes, so the comparison covers the rounding across the range
    // (they reach all 256 red codes; the bound leaves room for scenes to change).
    assert!(
        distinct.len() > 200,
        "{} distinct red codes",
        distinct.len()
    );
    // A non-finite colour is the same error as in an f64 image.
    let huge = beyond_f32_scene();
    let opts = FastOptions::default();
    let a = fast::render(&huge, &opts).unwrap_err();
    let b = fast::render_into_u8(&huge, &opts, &mut img).unwrap_err();
    assert!(matches!(a, FastError::NonFinite { .. }), "{a}");
    assert_eq!(a.to_string(), b.to_string());
}

#[test]
fn an_f32_image_holds_the_f64_images_values() {
    // One sample per pixel: every value the fast path stores is an f32 result, so the f32 image
    // widens to the f64 image bit for bit (every case: flat, Gouraud, Phong, every effect set).
    // Nine samples: the mean of each pixel is computed in f64 and rounded once to f32.
    let opts = FastOptions::default();
    let mut img = phong_oracle::image_io::ImageF32::new(0, 0, [0.0; 4]);
    for (name, s) in cases() {
        let want = fast::render(&s, &opts).unwrap();
        fast::render_into_f32(&s, &opts, &mut img).unwrap();
        same_bits(&want, &img.to_image()).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let mut s = sphere_scene(3, 70, Shading::Phong);
    s.render.samples_per_pixel = 9;
    let want = fast::render(&s, &opts).unwrap();
    fast::render_into_f32(&s, &opts, &mut img).unwrap();
    let narrowed = phong_oracle::image_io::Image {
        pixels: want
            .pixels
            .iter()
            .map(|p| p.map(|c| c as f32 as f64))
            .collect(),
        ..want.clone()
    };
    same_bits(&narrowed, &img.to_image()).unwrap();
    // The check can fail: a sum times 1/9 is rarely an f32 value already (with 16 samples every
    // mean would be, 1/16 being a power of two), so comparing with the unrounded image fails.
    assert!(same_bits(&want, &img.to_image()).is_err());
    // A non-finite colour is the same error, at the same pixel, as in an f64 image.
    let huge = beyond_f32_scene();
    let a = fast::render(&huge, &opts).unwrap_err();
    let b = fast::render_into_f32(&huge, &opts, &mut img).unwrap_err();
    assert!(matches!(a, FastError::NonFinite { .. }), "{a}");
    assert_eq!(a.to_string(), b.to_string());
}
