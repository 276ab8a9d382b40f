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

// ---- BSP ------------------------------------------------------------------------------------

// ---- fast path --------------------------------------------------------------------------------

// ---- image comparison -------------------------------------------------------------------------

// ---- grading ----------------------------------------------------------------------------------

// ---- cross-renderer fixtures ------------------------------------------------------------------
