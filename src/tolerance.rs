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

// ---- BSP ------------------------------------------------------------------------------------

// ---- fast path --------------------------------------------------------------------------------

/// Relative error of the fast path's vectorised `max(0, x)^n = exp2(n log2 x)` (`fast::simd`), as
/// a function of y = n log2 x, in units of U32.
///
/// Derivation. log2: m - 1 is exact (Sterbenz, m in [2^-1/2, 2^1/2)), m + 1 and the division
/// round once each (t: 2u), the odd polynomial in t^2 adds 2u, 2 t p and the factor log2(e) 3u:
/// 8u relative on log2 m, whose magnitude is <= |log2 x|; adding the exponent rounds once more:
/// |d log2 x| <= 9u |log2 x| + 1.1e-9 (series truncation t^11 / 11 with |t| <= 0.1716, times
/// log2 e). y = n log2 x rounds once: |dy| <= 10u |y| + 1.1e-9 n. exp2: y - round(y) is exact,
/// g = f ln 2 rounds twice, the degree-7 Horner polynomial (7 mul + 7 add, value in [0.7, 1.42])
/// 8u, truncation 5e-9 < 0.1u, scaling by 2^k exact: 10u. An error dy in y is a relative error
/// ln 2 dy in 2^y. Total: 10u + ln 2 (10u |y| + 1.1e-9 n), doubled for second-order terms and
/// margin.
pub fn fast_pow_rel(y_abs: f64, n: f64) -> f64 {
    2.0 * (10.0 * U32 + std::f64::consts::LN_2 * (10.0 * U32 * y_abs + 1.1e-9 * n))
}

/// Absolute error bound of the fast `max(0, x)^n` for an exact value `want` = x^n: the relative
/// bound of [`fast_pow_rel`] at y = log2(want), plus 2^-125 for results the fast path flushes to
/// zero (y < -126) or that go subnormal in the final scaling. Units: the power's own (<= 1).
pub fn fast_pow_abs(want: f64, n: f64) -> f64 {
    let y = if want > 0.0 { want.log2().abs() } else { 0.0 };
    want * fast_pow_rel(y, n) + 2f64.powi(-125)
}

/// How far (raster pixels) snapping to 8 subpixel bits can move an edge: each vertex moves by at
/// most half a fixed-point step (2^-9 px) per axis, so by at most sqrt(2) 2^-9 = 2.8e-3 px, and
/// a point of an edge between two moved vertices by at most the larger of the two. Units: px.
pub const FAST_SNAP_PX: f64 = std::f64::consts::SQRT_2 / 512.0;

/// Relative error of the fast path's f32 vertex transform, as a fraction of a vertex's raster
/// magnitude (its distance in pixels from the image centre plus the image's half diagonal).
///
/// Derivation: the camera-relative position is exact to f32 rounding (one rounding, u); the
/// rotation is a 3-term dot product (5 ops), the projection scale one multiply, near-plane
/// clipping a lerp (4 ops) and the perspective division and viewport map 4 more: ~12 roundings,
/// each relative to the magnitude of the quantity, which in raster terms is the vertex's raster
/// magnitude. Doubled for margin: gamma(24, U32) = 1.4e-6.
pub const FAST_VERTEX_RASTER_REL: f64 = gamma(24, U32);

/// Samples closer than this to an edge (whose endpoints have raster magnitudes up to `mag_px`)
/// may be covered differently by the fast path than by exact arithmetic: snapping plus the f32
/// transform error of the endpoints. Units: px.
pub fn fast_coverage_slack_px(mag_px: f64) -> f64 {
    FAST_SNAP_PX + FAST_VERTEX_RASTER_REL * mag_px
}

/// Plane thickness of the fast path's own BSP (`fast::bsp`), relative to `Scene::extent()`.
///
/// Derivation: a vertex's signed distance n.P - d is computed in f64 from world positions of
/// magnitude <= extent (plus the eye's offset, which the scene bounds include): about 8 operations,
/// each with relative error U64 of the extent, so round-off is below gamma(8) extent = 8.9e-16
/// extent; split points carry one more interpolation (a few U64). 1e-9 is six orders above that
/// (vertices shared by adjacent triangles classify the same way) and far below any feature of a
/// scene one would draw (a 1 km scene: 1 micrometre). Units: world length / world length.
pub const FAST_BSP_PLANE_EPS_REL: f64 = 1e-9;

// ---- image comparison -------------------------------------------------------------------------

// ---- grading ----------------------------------------------------------------------------------

// ---- cross-renderer fixtures ------------------------------------------------------------------
