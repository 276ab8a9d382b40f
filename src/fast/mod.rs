//! The fast f32 rasterizer: the same scenes and conventions as the reference (docs/conventions.md),
//! tiled, multi-threaded, eight samples per step, paying only for the effects a scene calls for.
//!
//! Split by trust: this module never imports `crate::reference`. It reads the shared
//! [`crate::scene`] types and computes everything itself; the two renderers meet only where
//! images are compared (tests, benchmarks, `diff`).
//!
//! Pipeline (one module per stage):
//! - [`plan`]: the effects the scene calls for ([`crate::scene::Effects`]) and the kernel that
//!   runs; `render --explain` prints it.
//! - [`setup`]: camera-relative f32 transform, homogeneous near/far and guard-band clipping,
//!   8-subpixel-bit snapping, interpolation planes.
//! - [`bin`]: 64 x 64 tile binning in draw order.
//! - [`raster`]: integer edge functions with the top-left rule, 8 x 8 block trivial accept /
//!   reject, 8-wide evaluation, front faces first and hidden back faces skipped per block (the
//!   draw-order image bit for bit), early depth test, shading once per visible sample.
//! - [`kernels`]: the shading kernels, specialised per effect set.
//! - [`bsp`]: the fast path's own BSP order for painter's drawing.
//! - [`solid`]: objects whose back faces no sample can show (closed, star-shaped, seen from
//!   outside), found once per scene by [`Prepared`]; their back faces are dropped in setup.
//! - [`cluster`]: runs of 64 triangles of such objects that setup would drop whole, proven from a
//!   per-scene summary and skipped before the source pass reads them.
//! - [`share`]: the triangle vertices that are one vertex (same position, normal and material),
//!   found once per scene by [`Prepared`], so that a frame shades each Gouraud vertex once per
//!   setup chunk.
//! - [`simd`]: the 8-lane types, compiled for AVX2+FMA (chosen at run time) and a portable
//!   fallback, which give the same bits.
//!
//! Choices the conventions leave open (listed in docs/conventions.md too):
//! - A vertex normal of zero length (no normal could be had) is replaced by the face normal where
//!   one vertex normal is evaluated (Gouraud, provoking vertex); Phong interpolates the vertex
//!   normals as they are and uses the face normal where the interpolated one has zero length
//!   (docs/conventions.md#shading-modes). The reference makes the same choices.
//! - Perspective-correct barycentrics are clamped to [0, 1] per sample, so samples covered by the
//!   snapped triangle but just outside the exact one do not extrapolate attributes.
//! - Multi-sampling: a pixel's colour is the mean over its k x k samples of the shaded colour
//!   where covered and the background where not; alpha is the covered fraction.
//! - Uncovered pixels hold the background colour with alpha 0.
//! - Depth: the z-buffer stores 1/w (perspective; larger is nearer) or minus the view depth
//!   (orthographic), interpolated linearly in screen space; ties keep the first drawn (`GL_LESS`).

pub mod bin;
pub mod bsp;
pub mod cluster;
pub mod kernels;
pub mod plan;
pub mod raster;
pub mod render;
pub mod setup;
pub mod share;
pub mod simd;
pub mod solid;

pub use bsp::{Fragment, painter_order};
pub use kernels::KernelId;
pub use plan::{Plan, plan};
pub use simd::Isa;
pub use solid::{Refusal, Solid, certify};

use crate::image_io::{Image, ImageF32, ImageU8};
use crate::scene::{Scene, Shading, Visibility};
use std::path::PathBuf;

/// How to render. `Default`: the scene's own settings, specialised kernel, all cores, no bar.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FastOptions {
    /// Override every triangle's shading mode.
    pub shading: Option<Shading>,
    /// Override `[render] visibility`.
    pub visibility: Option<Visibility>,
    /// Override `[render] samples_per_pixel` (a square number k*k; anything else is an error).
    pub spp: Option<u32>,
    /// Run the all-effects kernel instead of the one specialised to the scene (for tests and
    /// benchmarks: the two must give the same image).
    pub force_general: bool,
    /// Z-buffer: rasterize every tile's triangles in draw order, without drawing front faces
    /// first and without skipping triangles hidden behind them (for tests and benchmarks: the
    /// two must give the same image).
    pub draw_order: bool,
    /// Frames of a [`Prepared`] scene: set up every back face of the objects whose hidden back
    /// faces are skipped, instead of skipping whole the clusters of them that setup would drop
    /// ([`cluster`]; for tests and benchmarks: the two must give the same image).
    pub keep_clusters: bool,
    /// Shade every tile with the general loop of the shading phase (any mix of shading modes and
    /// materials), instead of the loop made for a tile whose triangles are all Phong-shaded with
    /// one material or all Gouraud-shaded (for tests and benchmarks: the two must give the same
    /// image).
    pub mixed_tiles: bool,
    /// Frames of a [`Prepared`] scene: shade each Gouraud triangle's three vertices on their
    /// own, instead of once per vertex that triangles of a setup chunk share ([`share`]; for
    /// tests and benchmarks: the two must give the same image).
    pub unshared_vertices: bool,
    /// Worker threads (None: rayon's global pool).
    pub threads: Option<usize>,
    /// Show a progress bar on stderr (hidden when stderr is not a terminal).
    pub progress: bool,
    /// Force an instruction set (None: the best the CPU has, [`Isa::detect`]). Both give the
    /// same bits; the tests check it.
    pub isa: Option<Isa>,
}

/// Why a fast render could not be made. Always the input's fault or the environment's: the CLI
/// exits with code 2.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FastError {
    #[error(
        "{}: a vertex or light is {distance:.3e} from the eye, beyond the fast path's f32 range ({:.0e}); use --renderer reference",
        file.display(),
        render::MAX_RELATIVE_COORD
    )]
    OutOfRange { file: PathBuf, distance: f64 },
    #[error("--spp {0}: must be a square number k*k from 1 to 256")]
    Spp(u32),
    #[error("cannot start the worker threads: {0}")]
    Threads(String),
    #[error(
        "{}: the fast path's f32 arithmetic gave a non-finite value at pixel ({x}, {y}): the scene's values exceed f32's range (3.4e38) there; use --renderer reference",
        file.display()
    )]
    NonFinite { file: PathBuf, x: u32, y: u32 },
}

/// Renders `scene`: linear RGB with coverage as alpha (f32 results stored as f64), row 0 at the
/// top, `scene.camera.width x height` pixels.
///
/// Memory: besides the image, a frame uses ~270 bytes per triangle of working memory (source
/// and setup triangles, bins), which is kept after the frame for the next one (one set per
/// process, for scenes of up to 2^20 triangles), so that a frame does not pay for newly mapped
/// memory.
pub fn render(scene: &Scene, opts: &FastOptions) -> Result<Image, FastError> {
    let mut img = Image::new(0, 0, [0.0; 4]);
    render_into(scene, opts, &mut img)?;
    Ok(img)
}

/// [`render()`] into an existing image, reusing its memory when it has the scene's size (every
/// pixel is overwritten). For animation loops and benchmarks: a fresh 1024 x 1024 RGBA f64 image
/// is 32 MiB of newly mapped pages, whose first-touch page faults cost as much as drawing.
pub fn render_into(scene: &Scene, opts: &FastOptions, img: &mut Image) -> Result<(), FastError> {
    let p = plan::plan_to_render(scene, opts);
    render::render_with(scene, render::Known::NOTHING, opts, &p, false, img)
}

/// [`render_into`] into an f32 image: the same values (the fast path computes in f32; only a
/// multi-sampled mean is rounded once more, to f32), half the bytes written per frame. What a
/// GPU renderer's RGBA32F read-back gives, hence what the peer benchmark compares.
pub fn render_into_f32(
    scene: &Scene,
    opts: &FastOptions,
    img: &mut ImageF32,
) -> Result<(), FastError> {
    let p = plan::plan_to_render(scene, opts);
    render::render_with(scene, render::Known::NOTHING, opts, &p, false, img)
}

/// [`render_into`] into an 8-bit image: each pixel the linear-encoded PNG codes of [`render()`]'s
/// pixel (docs/conventions.md#images-and-alpha; [`ImageU8::from_image`] of its image, bit for bit),
/// a quarter of the bytes of an f32 image. What a GPU renderer's RGBA8 colour read-back gives, as
/// stock pyrender's does. A non-finite colour is the same error as in an f64 image.
pub fn render_into_u8(
    scene: &Scene,
    opts: &FastOptions,
    img: &mut ImageU8,
) -> Result<(), FastError> {
    let p = plan::plan_to_render(scene, opts);
    render::render_with(scene, render::Known::NOTHING, opts, &p, false, img)
}

/// A scene prepared for many frames: [`render()`] and its variants, with the objects whose back
/// faces can never be seen found once ([`certify`], [`solid`]), so that each frame whose camera
/// sees them from outside skips their back faces (half the triangles of a closed mesh). Holds the
/// scene borrowed, so the certificates cannot go stale: the scene cannot change while it lives.
///
/// Its images have the same coverage as [`render()`]'s and the same colours except, rarely, at
/// samples on a silhouette edge, where rounding decided between a front and a back face at equal
/// depth (see [`solid`]). Whole clusters of back faces are skipped before setup reads them
/// ([`cluster`]), with no change to the image, and each Gouraud vertex that triangles share is
/// shaded once per setup chunk ([`share`]), with no change to the image either. Preparing the
/// 81,920-triangle sphere takes two or three of its frames (`cargo bench --bench fast --
/// prepare`; figures in `benches/README.md`), paid once per scene.
#[derive(Debug, Clone)]
pub struct Prepared<'a> {
    scene: &'a Scene,
    solids: Vec<Result<Solid, Refusal>>,
    /// The certificates alone, as the frame takes them.
    certified: Vec<Option<Solid>>,
    /// Summaries of the certified objects' triangles, [`cluster::CLUSTER`] at a time.
    clusters: Vec<Option<cluster::Cluster>>,
    /// The triangle vertices that share a vertex, per setup chunk ([`share`]).
    shared: share::SharedVertices,
    /// The source triangles, kept from one frame to the next.
    sources: render::KeptSources,
    /// The shared vertices' positions, which a frame reads once `sources` is kept.
    positions: share::VertexPositions,
}

impl<'a> Prepared<'a> {
    /// Certifies each object of `scene` (in parallel).
    pub fn new(scene: &'a Scene) -> Prepared<'a> {
        use rayon::prelude::*;
        let solids: Vec<Result<Solid, Refusal>> = scene
            .objects
            .par_iter()
            .map(|o| certify(&scene.triangles[o.triangles.clone()]))
            .collect();
        let certified: Vec<Option<Solid>> = solids.iter().map(|s| s.ok()).collect();
        let clusters = cluster::clusters(&scene.triangles, &certified);
        let shared = share::SharedVertices::of(&scene.triangles);
        let positions = if scene.triangles.len() <= render::KEEP_SCRATCH_TRIANGLES {
            share::VertexPositions::of(&scene.triangles, &shared)
        } else {
            share::VertexPositions::default()
        };
        Prepared {
            scene,
            solids,
            certified,
            clusters,
            shared,
            sources: Default::default(),
            positions,
        }
    }

    pub fn scene(&self) -> &'a Scene {
        self.scene
    }

    /// How many source triangles the scene keeps from its last frame for the next (only their
    /// camera-relative positions and back-face flags are then written again), or None when it
    /// keeps none (no frame yet, or one is being rendered).
    pub fn kept_sources(&self) -> Option<usize> {
        self.sources.kept()
    }

    /// One certificate per object of the scene, or why there is none (its back faces are then
    /// always drawn).
    pub fn solids(&self) -> &[Result<Solid, Refusal>] {
        &self.solids
    }

    /// Per object, whether a frame with `opts` skips its back faces: certified, seen from
    /// outside, and drawn with the z-buffer.
    pub fn hidden_back_faces(&self, opts: &FastOptions) -> Vec<bool> {
        let p = plan::plan_to_render(self.scene, opts);
        if p.visibility != Visibility::ZBuffer {
            return vec![false; self.solids.len()];
        }
        let view = setup::View::new(&self.scene.camera, p.k);
        render::hidden_back_faces(self.scene, &self.certified, &view)
    }

    /// [`plan()`] with, per object, whether its back faces are skipped and why, and how many of
    /// its clusters ([`cluster`]) the frame skips whole.
    pub fn plan(&self, opts: &FastOptions) -> Plan {
        let mut p = plan(self.scene, opts);
        let skipped = self.hidden_back_faces(opts);
        // Counted from the frame's own decision (`cluster::skipped`), per object.
        let (mut clusters, mut clusters_skipped) =
            (vec![0; self.solids.len()], vec![0; self.solids.len()]);
        let view = setup::View::new(&self.scene.camera, p.k);
        let cam = cluster::ClusterCamera::new(&self.scene.camera, &view);
        let chunks = self.scene.triangles.len().div_ceil(render::CHUNK);
        let mask = if opts.keep_clusters {
            vec![0; chunks]
        } else {
            cluster::skipped(&self.clusters, &skipped, &cam, chunks)
        };
        for (i, c) in self.clusters.iter().enumerate() {
            if let Some(c) = c {
                clusters[c.object] += 1;
                clusters_skipped[c.object] += (mask[i / 64] >> (i % 64) & 1) as usize;
            }
        }
        p.back_faces = self
            .solids
            .iter()
            .zip(skipped)
            .enumerate()
            .map(|(o, (s, skip))| plan::BackFaces {
                skipped: skip,
                why: match s {
                    Err(r) => format!("drawn: {r}"),
                    Ok(s) if skip => format!(
                        "skipped: closed and star-shaped, in a ball of radius {:.4} seen from outside; {} of {} clusters of {} triangles skipped whole before setup",
                        s.radius,
                        clusters_skipped[o],
                        clusters[o],
                        cluster::CLUSTER
                    ),
                    Ok(_) if p.visibility != Visibility::ZBuffer => {
                        "drawn: closed and star-shaped, but painter's order draws every fragment"
                            .into()
                    }
                    Ok(s) => format!(
                        "drawn: closed and star-shaped, but its ball (radius {:.4}) is not wholly between the near and far planes",
                        s.radius
                    ),
                },
                clusters: clusters[o],
                clusters_skipped: clusters_skipped[o],
            })
            .collect();
        p
    }

    /// [`render()`] of the prepared scene.
    pub fn render(&self, opts: &FastOptions) -> Result<Image, FastError> {
        let mut img = Image::new(0, 0, [0.0; 4]);
        self.render_into(opts, &mut img)?;
        Ok(img)
    }

    /// [`render_into`] of the prepared scene.
    pub fn render_into(&self, opts: &FastOptions, img: &mut Image) -> Result<(), FastError> {
        self.render_any(opts, img)
    }

    /// [`render_into_f32`] of the prepared scene.
    pub fn render_into_f32(&self, opts: &FastOptions, img: &mut ImageF32) -> Result<(), FastError> {
        self.render_any(opts, img)
    }

    /// [`render_into_u8`] of the prepared scene.
    pub fn render_into_u8(&self, opts: &FastOptions, img: &mut ImageU8) -> Result<(), FastError> {
        self.render_any(opts, img)
    }

    fn render_any<I: render::FastImage>(
        &self,
        opts: &FastOptions,
        img: &mut I,
    ) -> Result<(), FastError> {
        let p = plan::plan_to_render(self.scene, opts);
        let known = render::Known {
            solids: &self.certified,
            clusters: &self.clusters,
            shared: &self.shared,
            sources: Some((&self.sources, &self.positions)),
        };
        render::render_with(self.scene, known, opts, &p, false, img)
    }
}

/// For every pixel (row-major), how many triangles cover its sample: the rasterizer's coverage with
/// depth testing and shading off, through the same setup, bins, blocks and edge functions as
/// [`render()`]. A mesh that tiles a region must give exactly 1 inside it
/// (docs/conventions.md#coverage-and-the-top-left-rule). Uses one sample per pixel whatever the
/// scene's `samples_per_pixel`.
pub fn coverage_counts(scene: &Scene, opts: &FastOptions) -> Result<Vec<u32>, FastError> {
    let mut s = scene.clone();
    s.render.samples_per_pixel = 1;
    let p = plan::plan_to_render(&s, opts);
    let mut img = Image::new(0, 0, [0.0; 4]);
    render::render_with(&s, render::Known::NOTHING, opts, &p, true, &mut img)?;
    Ok(img.pixels.iter().map(|p| p[3] as u32).collect())
}
