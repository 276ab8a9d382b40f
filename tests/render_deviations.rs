//! The renderer-level mistakes of docs/mistakes.md: each changes the image of a scene where it
//! matters and nothing where it must not (tier: exact, bit for bit). Also: painter's mode, and
//! bit-identical output for any thread count.

mod render_support;

use glam::DVec3;
use phong_oracle::image_io::Image;
use phong_oracle::reference::{Deviation, RenderOptions, render, render_painter};
use phong_oracle::scene::{Scene, Shading};
use render_support::{fixture, scene, triangles};

fn bits(img: &Image) -> Vec<[u64; 4]> {
    img.pixels.iter().map(|p| p.map(f64::to_bits)).collect()
}

fn with(d: Deviation) -> RenderOptions {
    RenderOptions {
        deviations: d.into(),
        ..Default::default()
    }
}

fn same(s: &Scene, a: &RenderOptions, b: &RenderOptions) -> bool {
    bits(&render(s, a)) == bits(&render(s, b))
}

fn changes(s: &Scene, d: Deviation) -> bool {
    !same(s, &RenderOptions::default(), &with(d))
}

#[test]
fn y_flipped_is_the_correct_image_upside_down() {
    let s = fixture("near_plane");
    let right = render(&s, &RenderOptions::default());
    let flipped = render(&s, &with(Deviation::YFlipped));
    assert_ne!(bits(&right), bits(&flipped));
    assert_eq!(bits(&right.flipped_y()), bits(&flipped));
}

#[test]
fn flipped_normals_flip_face_and_area_weighted_normals_but_not_obj_vn() {
    // The cube's inline triangles: face normals and area-weighted vertex normals both flip.
    assert!(changes(
        &fixture("cube_two_lights"),
        Deviation::FlippedNormals
    ));
    let mut gouraud = fixture("cube_two_lights");
    gouraud
        .triangles
        .iter_mut()
        .for_each(|t| t.shading = Shading::Gouraud);
    assert!(changes(&gouraud, Deviation::FlippedNormals));
    // The icosphere's vn come from the file: Phong shading only uses them, so nothing changes.
    assert!(!changes(&fixture("icosphere"), Deviation::FlippedNormals));
}

#[test]
fn unnormalized_normals_matter_for_phong_only() {
    let s = fixture("icosphere");
    assert!(changes(&s, Deviation::UnnormalizedNormals));
    // Flat and Gouraud never interpolate a normal.
    for mode in [Shading::Flat, Shading::Gouraud] {
        let opts = RenderOptions {
            shading: Some(mode),
            ..Default::default()
        };
        let dev = RenderOptions {
            deviations: Deviation::UnnormalizedNormals.into(),
            ..opts
        };
        assert!(same(&s, &opts, &dev), "{mode:?}");
    }
}

#[test]
fn shading_deviations_force_that_mode_everywhere() {
    // The coloured scene mixes Phong (sphere) and a Gouraud override (floor).
    let s = fixture("colored_two_lights");
    for (d, mode) in [
        (Deviation::ShadingFlat, Shading::Flat),
        (Deviation::ShadingGouraud, Shading::Gouraud),
        (Deviation::ShadingPhong, Shading::Phong),
    ] {
        assert!(changes(&s, d), "{d}");
        let forced = RenderOptions {
            shading: Some(mode),
            ..Default::default()
        };
        assert!(same(&s, &with(d), &forced), "{d}");
    }
    // On a scene that is Phong throughout, shading_phong changes nothing.
    assert!(!changes(&fixture("icosphere"), Deviation::ShadingPhong));
}

#[test]
fn affine_interpolation_matters_only_where_perspective_does() {
    assert!(changes(
        &fixture("near_plane"),
        Deviation::AffineInterpolation
    ));
    // Flat shading interpolates nothing.
    assert!(!changes(
        &fixture("grid_2x2"),
        Deviation::AffineInterpolation
    ));
    assert!(!changes(
        &fixture("cube_two_lights"),
        Deviation::AffineInterpolation
    ));
}

#[test]
fn pixel_corner_sampling_shifts_the_samples_by_half_a_pixel() {
    let s = fixture("grid_2x2");
    let right = render(&s, &RenderOptions::default());
    let corner = render(&s, &with(Deviation::PixelCornerSampling));
    assert_ne!(bits(&right), bits(&corner));
    // The grid's edges are at raster x = 32.5, 64.5, 96.5 and y = 31.5, 63.5, 95.5 (world
    // +1/64 moves right and up). Sampled at (x, y) instead of (x + 0.5, y + 0.5), the covered
    // block moves from columns [32, 96) x rows [31, 95) to [33, 97) x [32, 96), and each pixel
    // shows what its up-left neighbour showed (flat colours per triangle are unchanged).
    let covered = |img: &Image, x: u32, y: u32| img.get(x, y)[3] == 1.0;
    assert!(covered(&right, 32, 31) && !covered(&corner, 32, 31));
    assert!(!covered(&right, 96, 95) && covered(&corner, 96, 95));
    for y in 1..128 {
        for x in 1..128 {
            assert_eq!(
                corner.get(x, y),
                right.get(x - 1, y - 1),
                "pixel ({x}, {y})"
            );
        }
    }
}

#[test]
fn illumination_level_deviations_do_not_change_coverage() {
    // A sample of the catalogue applied inside Lighting: colour changes, alpha never.
    let s = fixture("colored_two_lights");
    let right = render(&s, &RenderOptions::default());
    for d in [
        Deviation::LvInsteadOfRv,
        Deviation::MissingAmbient,
        Deviation::NoClamp,
    ] {
        let wrong = render(&s, &with(d));
        assert!(
            right
                .pixels
                .iter()
                .zip(&wrong.pixels)
                .all(|(a, b)| a[3] == b[3]),
            "{d}"
        );
        assert_ne!(bits(&right), bits(&wrong), "{d}");
    }
}

#[test]
fn the_image_is_bit_identical_for_any_thread_count() {
    let s = fixture("colored_two_lights");
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&s, &RenderOptions::default()))
    };
    let one = bits(&run(1));
    assert_eq!(one, bits(&run(2)));
    assert_eq!(one, bits(&run(5)));
}

fn fragments_of(s: &Scene) -> Vec<(Vec<DVec3>, usize)> {
    s.triangles
        .iter()
        .enumerate()
        .map(|(i, t)| (t.p.to_vec(), i))
        .collect()
}

#[test]
fn painter_mode_draws_fragments_in_order_without_a_depth_test() {
    // Unsplit triangles of a scene without overlaps: the z-buffer image, bit for bit.
    let grid = fixture("grid_2x2");
    assert_eq!(
        bits(&render(&grid, &RenderOptions::default())),
        bits(&render_painter(
            &grid,
            &RenderOptions::default(),
            &fragments_of(&grid)
        ))
    );
    // Split fragments shade like their source: cut every grid triangle at the midpoints of two
    // edges (dyadic, so the pieces tile it exactly) into a triangle and a quadrilateral.
    let mut split = Vec::new();
    for (i, t) in grid.triangles.iter().enumerate() {
        let [a, b, c] = t.p;
        let (ab, ac) = ((a + b) / 2.0, (a + c) / 2.0);
        split.push((vec![a, ab, ac], i));
        split.push((vec![ab, b, c, ac], i));
    }
    assert_eq!(
        bits(&render(&grid, &RenderOptions::default())),
        bits(&render_painter(&grid, &RenderOptions::default(), &split))
    );
    // Overlapping triangles: drawn far-then-near and near-then-far. The z-buffer shows the near
    // one either way; the painter shows whichever came last.
    let near = [
        DVec3::new(-1.0, -1.0, 1.0),
        DVec3::new(1.0, -1.0, 1.0),
        DVec3::new(0.0, 1.0, 1.0),
    ];
    let far = near.map(|p| p - DVec3::new(0.0, 0.0, 2.0));
    let s = scene(&format!(
        "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\nup = [0, 1, 0]\nfov_y_deg = 40\nwidth = 16\nheight = 16\n\
         [ambient]\nintensity = [1, 1, 1]\n[[material]]\nname = \"near\"\nka = 1\nalbedo = [1, 0, 0]\n\
         [[material]]\nname = \"far\"\nka = 1\nalbedo = [0, 0, 1]\n\
         [[object]]\nmaterial = \"far\"\ntriangles = {}\n[[object]]\nmaterial = \"near\"\ntriangles = {}\n",
        triangles(&[far]),
        triangles(&[near])
    ));
    let centre = |img: &Image| img.get(8, 8);
    assert_eq!(
        centre(&render(&s, &RenderOptions::default()))[..3],
        [1.0, 0.0, 0.0]
    );
    let near_first = vec![(near.to_vec(), 1), (far.to_vec(), 0)];
    assert_eq!(
        centre(&render_painter(&s, &RenderOptions::default(), &near_first))[..3],
        [0.0, 0.0, 1.0]
    );
}
