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

// ---- image comparison -------------------------------------------------------------------------

// ---- grading ----------------------------------------------------------------------------------

// ---- cross-renderer fixtures ------------------------------------------------------------------

// ---- hand calculations (tutorial-style numeric answers) -----------------------------------------

/// Half a unit in the third decimal: the rounding of a value written to three decimals (linear).
pub const THREE_DECIMALS: f64 = 5e-4;

/// How far a hand-computed `scale * x^n` may be from the exact value when the base x was rounded
/// to three decimals before the power and the result rounded to three decimals after it.
///
/// Derivation: first-order propagation, d(x^n)/dx = n x^(n-1), so rounding x by at most
/// [`THREE_DECIMALS`] moves `scale * x^n` by at most `scale * n * x^(n-1) * THREE_DECIMALS`
/// (x^(n-1) evaluated at x + THREE_DECIMALS to cover the second-order term for x < 1); rounding the
/// result adds another [`THREE_DECIMALS`].
pub fn three_decimal_power_bound(scale: f64, x: f64, n: f64) -> f64 {
    let x_hi = (x.abs() + THREE_DECIMALS).min(1.0);
    let slope = if n >= 1.0 {
        n * x_hi.powf(n - 1.0)
    } else {
        n / x.abs().max(THREE_DECIMALS).powf(1.0 - n)
    };
    scale * slope * THREE_DECIMALS + THREE_DECIMALS
}

/// Rigid motions (rotation + translation) of a whole configuration change the illumination only by
/// round-off, relative to the value plus the scale of the terms (linear).
///
/// Derivation: rotating a vector costs 9 mul + 6 add per component (a few ulps of the vector's
/// length, relative), translating costs one add per component but loses up to |t| / |P - light|
/// relative precision in the difference vectors (catastrophic cancellation). The property tests keep
/// |t| <= 100 and distances >= 0.1, a factor 1e3 on ~64 ops of [`ILLUMINATION_REL`], then (1 + n)
/// for the exponent: bound = ILLUMINATION_REL * 1e3 * (1 + n) * scale.
pub const RIGID_MOTION_REL: f64 = ILLUMINATION_REL * 1e3;

/// How far a dot product of two unit vectors moves when a student rounds both vectors' components
/// to three decimals (linear, unitless).
///
/// Derivation: |d(a.b)| <= sum_i |da_i| |b_i| + |a_i| |db_i| <= THREE_DECIMALS (|a|_1 + |b|_1), and
/// |v|_1 <= sqrt(3) for a unit vector: 2 sqrt(3) * 5e-4 = 1.73e-3.
pub const HAND_DOT: f64 = 2.0 * 1.732_050_807_568_877_2 * THREE_DECIMALS;

/// Roundings a hand calculation applies along one term's chain (the dot product, the power, the
/// product with the coefficients, the printed result), each worth [`THREE_DECIMALS`].
pub const HAND_ROUNDINGS: f64 = 3.0;

/// Absolute error of one f64 illumination term, in units of the term's scale att Ii K (linear).
///
/// Near a degenerate spot a term's *relative* error is unbounded (N.L = 1e-12 computed from
/// vectors of length 1 carries an absolute round-off of ~1e-16, i.e. 1e-4 relative), so the stable
/// statement is absolute: every dot product of unit vectors is within ILLUMINATION_REL of the exact
/// one, and x^n moves by at most n x^(n-1) dx <= n dx. Bound per term:
/// `ILLUMINATION_REL * (1 + n) * att * Ii * K`.
pub const ILLUMINATION_TERM_ABS: f64 = ILLUMINATION_REL;
