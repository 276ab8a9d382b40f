//! Every tolerance of the project, in one place, each with its units and derivation.
//!
//! Units: "linear" = linear radiance in [0, 1] (before encoding); "codes" = 8-bit PNG codes;
//! "world" = world-space length; "px" = raster-space pixels. `U64` / `U32` are the unit
//! round-offs of f64 / f32 (half an ulp of 1): 2^-53 and 2^-24. `gamma(n) = n u / (1 - n u)` bounds
//! the relative error of n chained floating-point operations (Higham; pbrt's `gamma`).

/// f64 unit round-off, 2^-53.
pub const U64: f64 = f64::EPSILON / 2.0;
/// f32 unit round-off, 2^-24.
pub const U32: f64 = f32::EPSILON as f64 / 2.0;

/// Higham's gamma(n) for unit round-off `u`: the relative error bound of n operations.
pub const fn gamma(n: u32, u: f64) -> f64 {
    let nu = n as f64 * u;
    nu / (1.0 - nu)
}

// ---- illumination (reference) -----------------------------------------------------------------

/// Relative error of one f64 illumination evaluation, against the exact real-number value.
///
/// Derivation: a normalisation (3 mul, 2 add, sqrt, 3 div: ~10 ops, each relative) for L and for V,
/// R = 2(N.L)N - L (3 ops per component), a dot product (5 ops), powf (libm: < 1 ulp, but the base's
/// relative error e becomes n e in x^n), then ~6 multiplies and adds per light. Counting 64 ops
/// leaves a margin of 2x for the sum over a few lights: gamma(64) = 7.1e-15. Callers multiply by
/// (1 + n) for the specular term's exponent.
pub const ILLUMINATION_REL: f64 = gamma(64, U64);

// ---- reference renderer ---------------------------------------------------------------------

/// Shewchuk's error bound for the floating-point filter of the orientation predicate
/// (`ccwerrboundA`, "Adaptive Precision Floating-Point Arithmetic and Fast Robust Geometric
/// Predicates", 1997): if |det| > (3 + 16 u) u (|left| + |right|), with det = left - right
/// computed in f64 from the two products of coordinate differences, the sign of det is exact.
/// Unitless (relative to the magnitude of the products). Not a tolerance on a result: below it
/// the predicate switches to exact arithmetic, so coverage stays exact.
pub const ORIENT2D_FILTER: f64 = (3.0 + 16.0 * U64) * U64;

/// Error of the world position of a rendered sample's surface point, relative to the scene
/// extent ([`crate::scene::Scene::extent`]), against the exact intersection of the sample's ray.
///
/// Derivation: the ray (raster -> NDC -> world, ~10 operations on coordinates bounded by the
/// extent) and Moller-Trumbore (two cross products, three dot products, a division: ~30) and
/// the barycentric weighted sum (~8) make ~48 roundings, each relative to the extent; an
/// independent closed-form computation in a test carries as many again. gamma(128) covers both
/// with margin: 1.4e-14. Units: world length / extent. Valid for rays meeting the plane at a
/// non-grazing angle (the test scenes keep |cos| >= 0.1; the error grows as 1 / |cos|, which is
/// applied by the caller).
pub const RAY_HIT_REL: f64 = gamma(128, U64);

/// Relative error of one shaded sample (linear radiance), beyond the position error above:
/// [`ILLUMINATION_REL`]'s 64 operations plus interpolation of the normal or of the Gouraud
/// colours (5 per component) and renormalisation (~10): gamma(96) = 1.1e-14. Units: relative to
/// the value (linear [0, 1]). Callers multiply by (1 + n) for the specular exponent, as for
/// [`ILLUMINATION_REL`].
pub const SHADED_SAMPLE_REL: f64 = gamma(96, U64);

// ---- BSP ------------------------------------------------------------------------------------

// ---- fast path --------------------------------------------------------------------------------

// ---- image comparison -------------------------------------------------------------------------

// ---- grading ----------------------------------------------------------------------------------

// ---- cross-renderer fixtures ------------------------------------------------------------------
