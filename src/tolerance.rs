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

/// Thickness of a BSP plane, relative to the scene size S (world units: eps = this x S, where S
/// is the length of the vector of the largest absolute coordinate per axis over the polygons, so
/// every vertex has |p| <= S). A vertex whose computed signed distance is within eps is *on* the
/// plane; a polygon with every vertex on it is coplanar and joins the node.
///
/// Derivation: the signed distance n.p - d of a vertex costs 5 operations on terms of size
/// <= S (|n| = 1, |d| <= S): error <= gamma(5) 2S. The plane's own normal is the cross product of
/// the two shorter edges (at the vertex opposite the longest edge L); their rounding (u S each,
/// then gamma(3) in the product) tilts the normal by about gamma(4) S 2L / (2 area), which moves
/// the polygon's vertices (at distance <= L) off its computed plane by gamma(4) S rho, where
/// rho = L^2 / (2 area) is the aspect ratio (2/sqrt 3 for an equilateral triangle). With a factor 2
/// of margin and rho up to 2^10 = 1024 (a triangle 1000 times longer than high):
/// 2 x 4 x 2^-53 x 2^10 = 2^-40 ~= 9.1e-13 (the distance's own gamma(5) 2S ~= 1.1e-15 is
/// negligible beside it). Needles beyond that are still handled: each node adds its source's
/// measured flatness to this thickness (`Node::thickness`).
/// Exactly-coplanar neighbours (the two triangles of a quad, mesh fans) thus join one node.
/// Why not larger: deliberate offsets of 1e-9 S (stacked decals, nearly coplanar layers) are
/// 1000 x thicker than this and are classified by side, so painter's order still matches the
/// z-buffer there.
pub const BSP_PLANE_THICKNESS_REL: f64 = 1.0 / (1u64 << 40) as f64;

/// Margin (relative to S) by which a bounding box of fragments must clear the thick plane for
/// the build to send the whole box to one side without classifying each vertex.
///
/// Derivation: the box's range of distances is (n.c - d) -+ |n|.e with c = (lo + hi) / 2 and
/// e = (hi - lo) / 2: about 12 operations on terms <= S, error <= gamma(12) 3S; a vertex's own
/// computed distance differs from its exact one by <= gamma(5) 2S (as above). Together < 50 u S;
/// gamma(64) = 7.1e-15 leaves margin. Only speed depends on it (a box inside the margin is
/// classified vertex by vertex), never the tree.
pub const BSP_BOX_MARGIN_REL: f64 = gamma(64, U64);

/// How far (relative to S, world units) a split's crossing point may lie from the exact
/// intersection of the source edge with the plane, and so how far a fragment's edges may lie from
/// the exact split line or source edge.
///
/// Derivation: x = a + (b - a) t with t = d_a / (d_a - d_b): the distances (gamma(5) 2S each),
/// their difference and quotient (2 ops), the step (3 ops on terms <= 2S). Stepping from the
/// nearer end keeps t <= 1/2, so t's relative error (gamma(8) plus the distances' share) scales
/// a step of at most S: about gamma(4) 3S + gamma(8) S + gamma(5) 2S < 30 u S. gamma(32) covers it
/// with a margin; repeated splits of one polygon add one such error each, and tests allow 4 levels.
pub const BSP_SPLIT_POINT_REL: f64 = gamma(32, U64);

/// Rounding of a ray-plane hit point o + t dir in the BSP tests, relative to (S + |o|) / cos
/// (cos = the angle between ray and plane normal), world units.
///
/// Derivation: t = (d - n.o) / (n.dir): 3 + 1 + 5 + 1 operations on terms <= S + |o|, then the
/// point (2 ops); the error along the ray is t's, magnified by 1 / cos when measured as a distance
/// to another plane. gamma(16) covers the 12 operations with margin.
pub const BSP_RAY_HIT_REL: f64 = gamma(16, U64);

/// Raster distance (px) from a fragment edge within which a sample's coverage may differ
/// between a split polygon and its fragments, for the BSP image tests' camera (perspective,
/// focal length f px per world unit at view depth >= z_min): the split points' world error
/// 4 x [`BSP_SPLIT_POINT_REL`] x S (four levels of splits) scaled by f / z_min, plus the
/// projection's rounding gamma(16) x (width + height). The tests compute it from this per-unit
/// factor: BSP_EDGE_BAND_PX = 4 BSP_SPLIT_POINT_REL S f / z_min + gamma(16) (w + h).
pub const BSP_EDGE_BAND_PROJECTION: f64 = gamma(16, U64);

// ---- fast path --------------------------------------------------------------------------------

/// Relative error of the fast path's vectorised `max(0, x)^n` (`fast::simd::Fx::clamped_pow`),
/// as a function of y = n log2 x and of n (the exponent as the kernels hold it, in f32).
///
/// Derivation, integer n up to `fast::simd::INT_POW_MAX` (repeated squaring). Any chain of
/// multiplications that forms x^n from x (here floor(log2 n) squarings and popcount(n) products)
/// rounds so that the computed value is x^n times a product of factors (1 + d_i)^(k_i), |d_i| <=
/// u, with sum k_i = n - 1 (Higham, Accuracy and Stability of Numerical Algorithms, section 3.1:
/// each rounding's factor is raised to the power with which its result enters x^n): relative
/// error at most gamma(n - 1) = (n - 1) u / (1 - (n - 1) u), taken as 2 (n - 1) u. It is 0 for n =
/// 0 and 1 (1 and 1 x are exact). Products that underflow into the subnormals lose relative
/// accuracy, but each rounds by at most 2^-150 absolutely and every factor is at most 1, so at
/// most 13 of them (n = 127, `fast::simd::squaring_multiplications`; n <= 128) add 13 2^-150,
/// inside the 2^-125 of [`fast_pow_abs`].
///
/// Derivation, any other n (exp2(n log2 x)). log2: m - 1 is exact (Sterbenz, m in [2^-1/2, 2^1/2)),
/// m + 1 and the division round once each (t: 2u), the odd polynomial in t^2 adds 2u, 2 t p and the
/// factor log2(e) 3u: 8u relative on log2 m, whose magnitude is <= |log2 x|; adding the exponent
/// rounds once more: |d log2 x| <= 9u |log2 x| + 1.1e-9 (series truncation t^11 / 11 with |t| <=
/// 0.1716, times log2 e). y = n log2 x rounds once: |dy| <= 10u |y| + 1.1e-9 n. exp2: y - round(y)
/// is exact, g = f ln 2 rounds twice, the degree-7 Horner polynomial (7 mul + 7 add, value in [0.7,
/// 1.42]) 8u, truncation 5e-9 < 0.1u, scaling by 2^k exact: 10u. An error dy in y is a relative
/// error ln 2 dy in 2^y. Total: 10u + ln 2 (10u |y| + 1.1e-9 n), doubled for second-order terms and
/// margin.
pub fn fast_pow_rel(y_abs: f64, n: f64) -> f64 {
    match crate::fast::simd::int_exponent(n as f32) {
        Some(k) => 2.0 * k.saturating_sub(1) as f64 * U32,
        None => 2.0 * (10.0 * U32 + std::f64::consts::LN_2 * (10.0 * U32 * y_abs + 1.1e-9 * n)),
    }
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

/// Absolute error of one f32 evaluation of the illumination model by the fast kernels, per unit
/// of `Ii Kd` (diffuse), for light/eye conditioning `kappa`.
///
/// Derivation: camera-relative positions are rounded once (u of |P - eye|); d = light - P then
/// carries an absolute error u (|light - eye| + |P - eye|), i.e. a relative error u kappa with
/// kappa = (|light - eye| + |P - eye|) / |light - P| (1 for directional lights). Each
/// normalisation (3 mul, 2 add, sqrt, div, 3 mul: 10 roundings) adds 10u to a direction; a dot
/// product of two unit vectors 5 more, and the products and sums of the terms ~10: a dot such as
/// N.L is within (10 + 10 + 5 + 10) u (kappa + 1) = 35u (kappa + 1) of the exact one.
pub fn fast_dot_abs(kappa: f64) -> f64 {
    35.0 * U32 * (kappa + 1.0)
}

/// Absolute error bound (linear) of one fast evaluation of
/// `I = Ka Ia + sum_i att Ii (Kd max(0, N.L) + Ks spec)`, given the sums over lights of att Ii Kd (`kd_ii`) and att Ii Ks (`ks_ii`) for the
/// channel, the exponent n and the conditioning kappa.
///
/// Derivation: the diffuse term inherits the dot error, [`fast_dot_abs`]. The specular base
/// R.V = 2 (N.L)(N.V) - L.V has twice that error (N.L enters twice); x^n turns an absolute base
/// error e into n x^(n-1) e <= n e: the growth of x^n error with n, hence the (1 + n) factor
/// (1 for the base itself). The pow itself adds at most [`fast_pow_rel`] at |y| <= 1/ln 2 (where
/// 2^y |y| peaks) times the value (<= 1). The ambient product and the final sums add 8u per unit
/// of the result (<= 1 + kd_ii + ks_ii). The reference's own error, ILLUMINATION_REL (1e-14), is
/// added so that the bound is against the oracle, not the exact value.
pub fn fast_eval_abs(kd_ii: f64, ks_ii: f64, n: f64, kappa: f64) -> f64 {
    let d = fast_dot_abs(kappa);
    let pow = fast_pow_rel(1.0 / std::f64::consts::LN_2, n);
    kd_ii * d
        + ks_ii * (2.0 * (1.0 + n) * d + pow)
        + 8.0 * U32 * (1.0 + kd_ii + ks_ii)
        + ILLUMINATION_REL * (1.0 + n) * (1.0 + kd_ii + ks_ii)
}

/// Absolute error of the fast path's perspective-correct barycentrics at a sample, for a
/// triangle whose smallest raster altitude is `h_min_px`, whose vertices have raster magnitude at
/// most `mag_px`, and whose vertices' view depths w_i have `depth_ratio` = max w_i / min w_i (1 in
/// orthographic views, and for a triangle at one depth).
///
/// Derivation: the interpolation planes are exact functions of the f32 vertex raster positions,
/// which are off by at most FAST_VERTEX_RASTER_REL mag_px (see there); an affine (screen-linear)
/// barycentric's gradient is 1 / altitude, so moving a vertex by delta changes it by at most
/// e = delta / h_min, and the three changes eps_i sum to zero (the perturbed triangle's affine
/// barycentrics b_i still sum to 1). The perspective-correct barycentric is
/// lambda_i = b_i Q_i / Q with Q_i = 1 / w_i and Q = sum_j b_j Q_j; with S = sum_j eps_j Q_j,
/// exactly, d lambda_i = (eps_i Q_i Q - b_i Q_i S) / (Q (Q + S)). Put eps_i = -(eps_j + eps_k)
/// (j, k the other two): the numerator over Q is -sum_{m = j, k} eps_m ((1 - lambda_i) Q_i +
/// lambda_i Q_m), linear in (eps_j, eps_k) over the hexagon |eps_j|, |eps_k|, |eps_j + eps_k| <= e,
/// so largest at a corner: (e, 0) gives e ((1 - lambda_i) Q_i + lambda_i Q_j) <= e Q_max, and
/// (e, -e) gives e lambda_i |Q_j - Q_k| <= e Q_max. And |S| <= 2 e Q_max (S = sum eps_j (Q_j - Q_min),
/// one term zero). With Q >= Q_min and r = Q_max / Q_min = `depth_ratio`:
/// |d lambda_i| <= e r / (1 - 2 e r), e itself (to first order) in the affine case r = 1. The
/// corners' bounds use 0 <= lambda_i <= 1: true of the samples this bound is for, covered and
/// farther than the snapping slack from every edge (`tests/fast_vs_reference.rs` skips the
/// others), where every b_i > 0. The test `perspective_barycentric_error_is_within_its_bound`
/// checks it on random triangles, and that e alone is not a bound once r > 1. Evaluating the planes (f64 base narrowed once, one f32
/// add) and U / Q (one division, one multiply) rounds 4 more times: 8u with margin.
pub fn fast_bary_abs(mag_px: f64, h_min_px: f64, depth_ratio: f64) -> f64 {
    perspective_bary_abs(FAST_VERTEX_RASTER_REL * mag_px / h_min_px, depth_ratio) + 8.0 * U32
}

/// An affine barycentric error `e` after the perspective division, for a depth ratio
/// r >= 1: e r / (1 - 2 e r) ([`fast_bary_abs`]); infinite (no bound) once 2 e r >= 1.
fn perspective_bary_abs(e: f64, depth_ratio: f64) -> f64 {
    let er = e * depth_ratio.max(1.0);
    if 2.0 * er >= 1.0 {
        return f64::INFINITY;
    }
    er / (1.0 - 2.0 * er)
}

/// Fast-vs-reference bound for a Gouraud sample: the vertex evaluations' error plus the
/// barycentric error times the largest colour difference across the triangle (two barycentrics
/// move, each weighting a difference of at most `colour_range`).
pub fn fast_gouraud_abs(eval_abs: f64, bary_abs: f64, colour_range: f64) -> f64 {
    eval_abs + 2.0 * bary_abs * colour_range + 4.0 * U32
}

/// Fast-vs-reference bound for a Phong sample: one evaluation's error plus the effect of the
/// barycentric error on the interpolated normal and on the position. Interpolated normals of a
/// triangle whose unit vertex normals differ by at most 2 move by 2 (2 bary_abs) and, after
/// renormalising a vector of length >= `n_min`, their direction by 4 bary_abs / n_min.
///
/// The position, in orthographic views, is interpolated: it moves by 2 bary_abs of the
/// triangle's size, a direction error of at most 2 bary_abs kappa in L and V. In perspective it
/// is rebuilt from the sample's ray as p = w d with w = 1 / Q (`fast::raster`'s `Rays`), Q the
/// triangle's screen-linear 1 / w. An error dQ scales p along its own ray, so V keeps its
/// direction and L turns by at most |p| (dQ / Q) / |L - p| <= kappa dQ / Q. With
/// Q = sum b_i Q_i (b_i the affine barycentrics) and affine errors that sum to zero, each at
/// most e <= bary_abs ([`fast_bary_abs`]'s e, before its perspective factor; bary_abs also covers
/// the rounding of evaluating Q), dQ <= 2 bary_abs max_i Q_i, so
/// dQ / Q <= 2 bary_abs `depth_ratio`, where depth_ratio = max w_i / min w_i over the triangle's
/// vertices (>= 1; pass 1 in orthographic views). The ray (an f64 base rounded once, an f32 lane
/// offset, one add, the product with w) carries 4u of |p| into L (times kappa) and into V (4u):
/// together at most (2 bary_abs depth_ratio + 8u) kappa, since kappa >= 1. The larger of the two
/// position terms is taken, so the bound holds for either form.
///
/// A dot product inherits the normal's and the position's terms, the specular base twice, and
/// x^n multiplies by n; doubled as the form before the rebuilt position was:
/// (kd_ii + 2 (1 + n) ks_ii) (4 bary_abs / n_min + position term) 2.
#[allow(clippy::too_many_arguments)]
pub fn fast_phong_abs(
    eval_abs: f64,
    bary_abs: f64,
    kd_ii: f64,
    ks_ii: f64,
    n: f64,
    n_min: f64,
    kappa: f64,
    depth_ratio: f64,
) -> f64 {
    let normal = 4.0 * bary_abs / n_min;
    let interpolated = 2.0 * bary_abs * kappa;
    let rebuilt = (2.0 * bary_abs * depth_ratio + 8.0 * U32) * kappa;
    eval_abs + (kd_ii + 2.0 * (1.0 + n) * ks_ii) * (normal + interpolated.max(rebuilt)) * 2.0
}

/// A clamp is skipped only when every channel's largest possible value is at most 1 minus this:
/// the margin absorbs the rounding of any renderer that evaluates the sum (a few terms in f32
/// carry a relative error of about 1e-6, far below 1e-3), so a skipped clamp could never have
/// changed a value. Units: linear.
pub const CLAMP_SKIP_MARGIN: f64 = 1e-3;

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

/// Default `--fail` threshold, linear: half an 8-bit code of the linear encoding, plus storage.
///
/// Derivation: a linear PNG stores round(255 v), so a pixel read back from it is within 0.5/255 of
/// the value that was encoded (exactly 0.5/255 at a rounding tie). An EXR stores f32(v), within
/// U32 |v| <= U32 of v for v in [0, 1]. Decoding (code / 255) and the difference are two f64
/// operations on values <= 1: gamma(4) covers them with room. So the same image written once as
/// an 8-bit linear PNG and once as an EXR differs by at most 0.5/255 + U32 + gamma(4) per channel
/// (1.9608e-3), and any difference beyond that changes at least one 8-bit code: it is visible in
/// every 8-bit output. Below it, two renders are indistinguishable on an 8-bit display.
pub const DIFF_FAIL_LINEAR_PNG: f64 = 0.5 / 255.0 + U32 + gamma(4, U64);

/// `--fail` default when a side is an 8-bit sRGB PNG, linear: the largest half-code of the sRGB
/// curve, plus storage.
///
/// Derivation: an sRGB PNG stores round(255 srgb(v)); reading it back gives srgb^-1(c / 255), and
/// v lies in [srgb^-1((c - 0.5)/255), srgb^-1((c + 0.5)/255)). The curve is convex, so the widest
/// half-interval is the top one: 1 - srgb^-1(254.5 / 255) = 4.454_750_3e-3 (computed by the test
/// `compare::tests::srgb_half_code_is_the_widest`, rounded up here at the 7th digit). Add U32 for an EXR on
/// the other side and gamma(8) for the powf and the difference. The price: in the darks an sRGB
/// code is finer (0.5/255/12.92 = 1.5e-4 at code 0), and this single threshold is looser there.
pub const DIFF_FAIL_SRGB_PNG: f64 = 4.454_751e-3 + U32 + gamma(8, U64);

/// Coverage (alpha) tolerance, linear [0, 1]: alpha is never sRGB-encoded, so one 8-bit half
/// code plus storage, as [`DIFF_FAIL_LINEAR_PNG`]. A pixel whose coverage differs by more is a
/// coverage mismatch; a pixel with alpha above it counts as covered.
pub const COVERAGE_TOL: f64 = DIFF_FAIL_LINEAR_PNG;

/// Smallest variance (linear^2) the Z-test divides by.
///
/// Derivation: a deterministic pixel (variance 0, e.g. the background) must still be allowed the
/// storage round-off of two f32 EXRs of a value <= 1, |difference| <= 2 U32. Flooring the
/// variance at (2 U32)^2 puts that difference at |z| <= 1, far inside any Sidak-corrected critical
/// value (|z| > 4 for images of more than 100 pixels at alpha = 0.01), while a real difference of
/// one 8-bit code (3.9e-3) is still z = 3.3e4 and is rejected.
pub const ZTEST_VARIANCE_FLOOR: f64 = (2.0 * U32) * (2.0 * U32);

/// Fraction of the per-channel Z-tests that must accept for the image to pass: Mitsuba 3's render
/// tests' rule (`count_nonzero(success) / 3 >= 0.9975 * pixel_count`). Not a round-off bound but
/// a policy: with the Sidak-corrected level, an unbiased image rejects a fraction of about
/// alpha / N of its tests (1.3e-5 for 768 tests), so 0.25 % leaves room for a few outliers (a
/// firefly, a variance estimate that is itself noisy) while a bias of a few standard errors
/// rejects several percent.
pub const ZTEST_PASS_FRACTION: f64 = 0.9975;

/// Agreement of this crate's FLIP (the nv-flip crate, C++ FLIP, f32) with the flip-evaluator
/// PyPI package's reported mean on the provenance fixture `fixtures/diff/flip_pair.toml`, in FLIP
/// units ([0, 1], so absolute = relative to 1).
///
/// Derivation: both run the same C++ FLIP in f32, but built by different compilers, which may
/// contract multiply-adds differently: a per-pixel value comes out of ~100 f32 operations (colour
/// transforms, spatial filters of ~50 taps, HyAB, feature terms), gamma(100, U32) = 6e-6. The
/// package reports the mean as an f32, which if summed naively over the fixture's 768 pixels
/// adds gamma(768, U32) relative, with the mean <= 1. Total gamma(868, U32) = 5.2e-5.
/// Measured (2026-12-13): our f64 mean equals the f64 mean of the package's error map exactly,
/// and differs from its f32 headline mean by 3.5e-8.
pub const FLIP_FIXTURE_TOL: f64 = gamma(868, U32);

/// Relative error of a metric (mean, RMS, PSNR) computed from a few
/// exactly representable values.
///
/// Derivation: the hand-made test images use dyadic values (k / 16, 1 / 2...), so every
/// difference, square and sum of a few dozen of them is exact in f64; what remains is one
/// division by the pixel count, one sqrt or log10 (libm: < 1 ulp, counted as 2 roundings) and one
/// scaling: 5 roundings, gamma(5) = 5.6e-16 relative.
pub const METRIC_REL: f64 = gamma(5, U64);

// ---- grading ----------------------------------------------------------------------------------

/// Default per-pixel `fail` threshold when grading a student's linear 8-bit PNG against the f64
/// reference, linear.
///
/// Derivation: a correct student renderer computes in f32; a few hundred operations per pixel
/// (transform, interpolation, normalisations, powf, a few lights) put its value within
/// gamma(256, U32) = 1.5e-5 (relative, values <= 1) of the exact one; the PNG rounds that to
/// within half a code (0.5/255); decoding and differencing add gamma(4, U64). A pixel beyond
/// 0.5/255 + gamma(256, U32) + gamma(4, U64) = 1.9761e-3 cannot come from a correct f32
/// renderer: it is at least one code off where the exact value is not near a rounding tie.
pub const GRADE_FAIL_LINEAR_PNG: f64 = DIFF_FAIL_LINEAR_PNG + gamma(256, U32);

/// As [`GRADE_FAIL_LINEAR_PNG`] for an sRGB PNG: the widest sRGB half code
/// ([`DIFF_FAIL_SRGB_PNG`]) plus the f32 renderer's gamma(256, U32) (the curve's slope is at most
/// 12.92 in encoded units, but the threshold is in linear units, where the f32 error is the
/// value's own).
pub const GRADE_FAIL_SRGB_PNG: f64 = DIFF_FAIL_SRGB_PNG + gamma(256, U32);

/// Default edge tolerance of image grading, pixels: one. A student renderer that snaps vertices
/// differently or breaks coverage ties by another rule than the top-left one moves an edge by at
/// most one pixel; the diff engine then matches the pixel with its 3 x 3 neighbourhood.
pub const GRADE_EDGE_TOLERANCE_PX: u32 = 1;

/// The image diagnosis's "far better" factor (unitless): a catalogue render explains a
/// submission only if its distance to it is at most this fraction of the correct render's.
///
/// Justification. Distances are mean absolute 8-bit code differences
/// ([`crate::grade::diagnosis::Codes::distance`]). A correct submission with independent,
/// symmetric noise n (JPEG-like artefacts, dithering) is at E|n| from the correct render and at
/// E|n - d| >= E|n| (the median of n is 0) from a render that differs by d at a pixel: a wrong
/// candidate is never *closer* in expectation, so its ratio is >= 1 up to sampling fluctuation
/// (tiny over thousands of pixels). A submission with mistake m and the same noise is at E|n| from
/// m's render and at E|n + d_m| from the correct one: the ratio is E|n| / E|n + d_m|, below 1/2 as
/// soon as the mistake's effect is about the noise's size. 1/2 keeps a factor 2 of margin on the
/// side of not blaming noise on a mistake. A pair of mistakes replaces the best single one only
/// if it is far better by the same factor (a single explanation is preferred, Occam).
pub const DIAGNOSIS_FRACTION: f64 = 0.5;

/// The noise floor of the image diagnosis, 8-bit codes (mean absolute code difference over
/// pixels and R, G, B): the best catalogue render must be at most this far from the submission,
/// i.e. it must explain the submission up to noise, not merely be less wrong than the correct
/// render.
///
/// Justification: uniform integer noise of +/-2 codes has E|n| = (0 + 1 + 1 + 2 + 2) / 5 = 1.2
/// codes; blockwise (JPEG-like, 8 x 8 blocks with a common offset of up to +/-2 codes plus
/// +/-1 per pixel) about 1.6. A residual of 3 codes is about twice the worst noise a submission
/// can carry and still be called an image of that mistake; a submission farther than that from
/// every candidate has something else wrong with it (another scene, a mistake outside the
/// catalogue) and gets no diagnosis.
pub const DIAGNOSIS_NOISE_FLOOR_CODES: f64 = 3.0;

/// Zero angular width in the 2D painter's-order test of `grade bsp` (the sine of an angle seen
/// from the eye, unitless): a segment seen edge-on (the eye on its line) or two fragments that
/// only share an end point subtend a zero angle in exact arithmetic.
///
/// Derivation: the BSP build puts points within [`BSP_PLANE_THICKNESS_REL`] S of their line
/// (S = scene size); seen from an eye at distance r >= S / 8 (exercise eyes sit among or around
/// the segments, not inside a vertex), such an offset subtends a sine of at most 8
/// BSP_PLANE_THICKNESS_REL = 7.3e-12, far above the round-off of the unit directions and their
/// cross product (gamma(12) = 1.3e-15). A real overlap of textbook exercises subtends degrees.
pub const GRADE_BSP_ZERO_SINE: f64 = 8.0 * BSP_PLANE_THICKNESS_REL;

/// How many of the closest single mistakes are combined with each other in pairs (5 * 4 / 2 =
/// 10 renders), besides the closest one with every other (about 20 more); all cached per scene,
/// so a class shares them. Not a tolerance: a cost bound.
pub const DIAGNOSIS_PAIR_POOL: usize = 5;

// ---- cross-renderer fixtures ------------------------------------------------------------------

// Used by `tests/xr_mitsuba.rs` and `tests/xr_pyrender.rs` (the committed Mitsuba 3 and pyrender
// fixtures, `fixtures/CROSS_RENDERERS.md`). "llvmpipe" is Mesa's CPU OpenGL driver that ran
// pyrender: every shader operation is an f32 operation, one rounding (U32) each.

/// Relative error of a unit direction `normalize(a - b)` evaluated by llvmpipe, per component,
/// before the cancellation factor. Derivation: a and b stored as f32 (2 roundings), the
/// difference (1), its length (3 mul + 2 add + sqrt = 6), the division (1): 10 roundings,
/// gamma(10). The absolute error of a component of the unit vector is this times
/// (1 + (|a| + |b|) / |a - b|): the rounding of a and b is relative to their own size, and
/// the difference can be much shorter than either. Unitless.
pub const LLVMPIPE_DIRECTION: f64 = gamma(10, U32);

/// Relative error of an attribute (world position, vertex normal, Gouraud colour) interpolated
/// by llvmpipe at a pixel centre, in units of (the attribute's range over the triangle) x
/// (the raster condition number |largest raster coordinate| / sqrt(2 area), which says how much
/// of the plane equation's value cancels). Derivation: the plane setup per coefficient (two
/// vertex differences, two products, a difference, a product with 1 / area: 6 roundings), the
/// evaluation a0 + dadx x + dady y (4), perspective correction (multiply by the interpolated
/// 1/w and divide: 2, and 1/w's own plane: counted in the same 6 + 4): 12 roundings, gamma(12).
pub const LLVMPIPE_INTERPOLATION: f64 = gamma(12, U32);

/// Absolute error of a dot product of two vectors of length <= 1 in f32 beyond the error of its
/// inputs: 3 products and 2 sums, gamma(5). The inputs' component errors e_a, e_b add
/// sqrt(3) (e_a + e_b) (Cauchy-Schwarz with |v|_2 <= 1 and the error vector's 2-norm
/// <= sqrt(3) x its largest component).
pub const LLVMPIPE_DOT: f64 = gamma(5, U32);

/// Relative error of llvmpipe's exp2 (gallivm `lp_build_exp2`: 2^floor(x) times a degree-5
/// minimax polynomial of the fraction). The polynomial's own relative error on [0, 1) is
/// 1.468e-7: computed from the coefficients in Mesa's `lp_bld_arit.c` (EXP_POLY_DEGREE 5) on a
/// 10^5-point grid in f64, rounded up to 1.47e-7. Its f32 evaluation (floor and fraction: 2, five
/// multiply-adds as 10 roundings) adds gamma(12). GLSL `pow(x, n)` is exp2(n log2 x) there.
pub const LLVMPIPE_EXP2_REL: f64 = 1.47e-7 + gamma(12, U32);

/// Absolute error of llvmpipe's log2 (gallivm `lp_build_log2`: exponent plus y P(y^2) with
/// y = (m - 1) / (m + 1), P of degree 4) for an argument in (0, 1], in units of (1 + |log2 x|).
/// The polynomial's error on m in [1, 2) is 3.9e-9 (same computation as [`LLVMPIPE_EXP2_REL`],
/// LOG_POLY_DEGREE 4); the f32 evaluation (y: 3 roundings; P: 4 multiply-adds and y^2, 9; the
/// final multiply-add, 2, relative to |log2 x| + 1): gamma(14). In pow(x, n) this becomes a
/// relative error ln 2 * n * (1 + |log2 x|) * LLVMPIPE_LOG2_ABS of the result.
pub const LLVMPIPE_LOG2_ABS: f64 = 3.9e-9 + gamma(14, U32);

/// Relative error of the rest of one light's term in f32: the attenuation 1 / (kc + kl d +
/// kq d^2) (d's relative error is counted by the caller; 5 roundings here, plus kc, kl, kq
/// stored as f32: 3), Ii, Kd, Ks stored as f32 (3) and the products and sum
/// att Ii (Kd cos + Ks spec) (4): gamma(15).
pub const LLVMPIPE_TERM_REL: f64 = gamma(15, U32);

/// How far (raster pixels) llvmpipe may move a triangle edge against the exact one: vertices
/// are snapped to its 8-bit subpixel grid (FIXED_ORDER 8 in Mesa's llvmpipe setup: 1/256 px),
/// which moves each endpoint by at most sqrt(2) / 512 = 0.0028 px and so the edge by no more;
/// the f32 vertex transform adds < 1e-4 px (about 10 roundings on coordinates <= 128 px:
/// 128 x gamma(10, U32) = 7.6e-5). A pixel centre farther than this from every projected edge
/// is covered by the same triangle in both renderers: coverage there is compared *exactly*.
/// One whole subpixel step, 1/256 = 0.0039 px, covers both terms.
pub const PYRENDER_SNAP_PX: f64 = 1.0 / 256.0;

/// Absolute error of the NDC depth z_ndc behind pyrender's depth image, in units of U32 via
/// gamma. Derivation: the vertex transform P V M (about 8 roundings on z_clip / w_clip, |z_ndc|
/// <= 1), llvmpipe's depth plane interpolation (6 roundings, as [`LLVMPIPE_INTERPOLATION`]
/// without the perspective step, the window depth lying in [0, 1]), storage in the
/// GL_DEPTH_COMPONENT32F buffer (1) and pyrender's z_ndc = 2 z_w - 1 (1), then its f32
/// linearization 2 n f / (f + n - z_ndc (f - n)): the product and difference round relative to
/// f + n, which is (f + n) / (f - n) <= 1.003 in NDC units for these scenes (2): 18 roundings.
/// The view depth's relative error is then d (f - n) / (2 n f) x this (the derivative of the
/// linearization) plus gamma(3) for its last product and division.
pub const PYRENDER_DEPTH_NDC_ABS: f64 = gamma(18, U32);

/// The Mitsuba variance image's own error, relative to the second moment. `render_mitsuba.py`
/// computes it as (m2 - m1^2) / spp from two per-pixel f32 means of spp samples each; Mitsuba's
/// image block sums samples sequentially in f32, so each mean carries a relative error up to
/// gamma(spp - 1, U32) (Higham 4.2), and m1^2 twice that plus a rounding. Where the true
/// variance is below ~3 spp U32 m2, the image holds cancellation noise (exactly 0 at dozens of
/// bright pixels of the fixtures) and the Z-test must not divide by it: the variance of the mean
/// is floored at `(3 gamma(spp - 1, U32) + 2 U32) m2 / spp` with m2 = mean^2 + spp variance
/// (see [`mitsuba_variance_floor`]). Unitless.
pub fn mitsuba_moment_rel(spp: u64) -> f64 {
    3.0 * gamma(spp.saturating_sub(1) as u32, U32) + 2.0 * U32
}

/// How many more Z-test rejections (expected count over a whole image) the reference's own
/// quadrature error may cause: the reference is a k x k midpoint estimate of the box integral
/// Mitsuba estimates, off by delta standard errors at some tests, which raises a test's
/// rejection probability from p0 to P(|Z + delta| > z*). The image may reject up to
/// (1 - ZTEST_PASS_FRACTION) = 0.25 % of its tests (about 50 for a sphere fixture) before it
/// fails, so an expected 1 extra rejection changes the verdict of an unbiased image by
/// essentially nothing, while it is far above what a converged reference gives (< 1e-3).
/// Units: tests.
pub const MITSUBA_QUADRATURE_REJECTIONS: f64 = 1.0;

/// The floor of one channel's variance of the mean (linear^2), from the Mitsuba mean and
/// variance of the pixel and the fixture's spp: [`mitsuba_moment_rel`] x m2 / spp.
pub fn mitsuba_variance_floor(mean: f64, variance: f64, spp: u64) -> f64 {
    let m2 = mean * mean + spp as f64 * variance;
    mitsuba_moment_rel(spp) * m2 / spp as f64
}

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

// ---- report (the interim peer gates; the cross-renderer tests derive their own) ----------------

/// Samples per pixel of the reference compared with Mitsuba: an 8 x 8 grid. Mitsuba's pixel is the
/// box-filtered integral over the pixel; the grid's quadrature error on smooth shading is
/// O(1/64) of the pixel's second-order variation, far below Mitsuba's standard error at 256 spp
/// (~1e-3 relative), so the Z-test measures Mitsuba's noise, not our quadrature.
pub const ZTEST_REFERENCE_SPP: u32 = 64;

/// Family-wise level of the fixtures' Z-tests (Mitsuba 3's own render tests use 0.01).
pub const ZTEST_ALPHA_FIXTURES: f64 = 0.01;

/// Per-channel bound between our reference and pyrender's float output on interior pixels
/// (linear): half an 8-bit code. Measured agreement is ~1e-7 (f32 shading in llvmpipe); the gate is
/// the visibility threshold, so any disagreement a person could see in 8 bits fails.
pub const PYRENDER_INTERIOR: f64 = DIFF_FAIL_LINEAR_PNG;

/// The report's gate between the fast path and the reference on fixture scenes (linear): half an
/// 8-bit code with 1 px of edge tolerance. The tested per-mode bounds (`fast_*_abs`) are far
/// tighter on interior samples; this gate asks that no difference be visible in an 8-bit image.
pub const FAST_REPORT_GATE: f64 = DIFF_FAIL_LINEAR_PNG;

// ---- grading policy ----

/// Slope of the error-based partial credit of an image task (`credit = "error"`), percent of the
/// task's points lost per percent of mean absolute difference. The score is
/// `max(0, 100 - slope * d) %` of the points, d = the mean absolute difference over every pixel
/// and R, G, B in percent of the 8-bit range (255 codes), each pixel taking its best match within
/// the edge tolerance. 10 is the rule of GMU's graphics101 autograders ("boost differences by an
/// extra 10x, since pixels may be subtly different"): an image whose every channel is off by 10 %
/// of the range scores 0; a correct 8-bit image (d <= 0.2 %, half a code) scores >= 98 %.
/// Unitless (percent per percent); an assignment may set another slope (`credit_slope`).
pub const GRADE_ERROR_CREDIT_SLOPE: f64 = 10.0;

/// Slack beyond the largest uncompressed PNG of an image task's size, bytes (1 MiB): what a file
/// may carry besides its pixels (an embedded ICC profile, a few KiB to ~0.5 MiB for the largest
/// common ones; text chunks written by image editors). See [`png_max_bytes`].
pub const PNG_ANCILLARY_SLACK_BYTES: u64 = 1 << 20;

/// The largest PNG file a submission of `width` x `height` pixels may be, bytes: beyond it the
/// file holds something else (or a decompression bomb's padding) and is refused before decoding.
///
/// Derivation: the largest pixel data a PNG can hold is 16-bit RGBA, 8 bytes a pixel, plus one
/// filter byte a row: (8 w + 1) h. Stored (uncompressed) deflate blocks add 5 bytes per 65,535
/// and zlib 6; chunks add 12 bytes each (a writer splitting IDAT into 8 KiB chunks adds 12 per
/// 8,192 bytes, 0.15 %). A 1 % margin covers the block and chunk overheads together; the
/// signature, IHDR and IEND are 57 bytes; [`PNG_ANCILLARY_SLACK_BYTES`] the rest.
pub const fn png_max_bytes(width: u32, height: u32) -> u64 {
    let raw = (8 * width as u64 + 1).saturating_mul(height as u64);
    raw.saturating_add(raw / 100 + 57 + PNG_ANCILLARY_SLACK_BYTES)
}

/// The largest text submission (an answers file, a BSP order), bytes (1 MiB). An answers file
/// holds four values of at most three numbers (under 200 bytes written out); a BSP order of the
/// largest tree `bsp --trace` prints (500 nodes, names of split fragments up to ~10 characters)
/// is under 6 KB. 1 MiB is 5,000 times that and still cheap to read: a larger file is not an
/// answer.
pub const TEXT_SUBMISSION_MAX_BYTES: u64 = 1 << 20;

/// How deep `grade submission` looks for an expected file below the upload's top folder
/// (folders). A student who zips the folder holding the files instead of the files adds one
/// level (Gradescope unpacks the zip into `submission/`); a GitHub upload of a repository with
/// the images under `out/` or `build/images/` adds two or three. Deeper is not a layout, and a
/// cost bound on hostile uploads.
pub const SUBMISSION_SEARCH_DEPTH: usize = 4;

/// The most directory entries `grade submission` reads while looking for expected files (a cost
/// bound: a repository upload with a `node_modules` or `target` folder holds 10^5 files; 20,000
/// entries take ~10 ms to list).
pub const SUBMISSION_SEARCH_ENTRIES: usize = 20_000;

/// The default time limit of the student's renderer on one scene (`[render] timeout`), seconds.
/// Gradescope stops an autograder after 10 minutes by default (its setting allows up to 40); an
/// assignment with a handful of scenes at 60 s each stays inside it, and a student renderer that
/// draws a few thousand triangles at 256 x 256 in Python takes seconds, not minutes.
pub const RENDER_TIMEOUT_SECONDS: f64 = 60.0;

/// How much of the student renderer's stderr the report quotes, bytes (the end of it: where the
/// error usually is). Gradescope shows test outputs of up to ~1 MB, but a student reads a screen.
pub const RENDER_LOG_TAIL_BYTES: usize = 2_000;

// ---- check: external renderers ------------------------------------------------------------

/// Half a 16-bit PNG code, linear encoding: a value read back from round(65535 v) is within
/// 0.5 / 65535 of v, plus the f64 decode (two operations, gamma(4) with room). Units: linear.
pub const CHECK_PNG16_LINEAR: f64 = 0.5 / 65535.0 + gamma(4, U64);

/// Half a 16-bit PNG code in the sRGB encoding, as linear: the decoding curve's slope is
/// largest at the top code, (2.4 / 1.055) ((1 + 0.055) / 1.055)^1.4 = 2.275, where half an 8-bit
/// code (0.5 / 255) maps to the 4.454751e-3 of [`DIFF_FAIL_SRGB_PNG`]; half a 16-bit code is 255 /
/// 65535 of that; plus the f64 decode. Units: linear.
pub const CHECK_PNG16_SRGB: f64 = 4.454_751e-3 * 255.0 / 65535.0 + gamma(8, U64);

/// Relative rounding of an f16 (EXR half) sample: half an ulp, 2^-11. Units: relative.
pub const CHECK_HALF_REL: f64 = 1.0 / 2048.0;

/// Below this magnitude f16 samples are subnormal, with a fixed absolute step of 2^-24: the
/// relative bound is applied to at least this value (2^-14 x 2^-11 = 2^-25 absolute, half the
/// subnormal step). Units: linear.
pub const CHECK_HALF_MIN_NORMAL: f64 = 1.0 / 16384.0;

/// Coverage slack of the `gpu` preset, raster px: dEQP lets a rasterizer with 8 subpixel bits
/// decide samples within one subpixel step, 2^-8 px, of an edge either way.
pub const CHECK_GPU_COVERAGE_SLACK_PX: f64 = 1.0 / 256.0;

/// Extra shading allowance of the `gpu` preset, in 8-bit codes of the scene's encoding. A policy,
/// not a derived bound: GPU `pow`, `normalize` and interpolators run in reduced precision that
/// varies by vendor and is not bounded by one formula (llvmpipe's exp2/log2, derived above, are
/// ~1.5e-7 relative; other drivers document looser transcendentals). Two codes admit that, while
/// the catalogue mistakes that change shading move interior pixels by many more (every bug of
/// `tests/check.rs` is still found at `f32`; `gpu` is not yet checked against a GPU renderer).
pub const CHECK_GPU_SHADING_CODES: f64 = 2.0;

/// The linear size of one 8-bit code at its widest for an encoding (1 / 255 linear; twice the
/// largest half-code interval, [`DIFF_FAIL_SRGB_PNG`], for sRGB). Units: linear.
pub fn check_code_linear(encoding: crate::scene::Encoding) -> f64 {
    match encoding {
        crate::scene::Encoding::Linear => 1.0 / 255.0,
        crate::scene::Encoding::Srgb => 2.0 * 4.454_751e-3,
    }
}

/// Smallest length of a Phong triangle's interpolated normal that `check` bounds (a lower bound
/// from the vertex normals' spread: min_i n_i . u, u the normalised sum). Below it the
/// renormalisation error 4 bary_abs / n_min of [`fast_phong_abs`] is unbounded in practice, and
/// such a triangle's interior samples are not held to a shading bound (their coverage still is).
pub const CHECK_PHONG_MIN_NORMAL: f64 = 0.05;

/// Raster coordinates (px) below which an edge endpoint exactly on the 1/256 px lattice is
/// reproduced exactly by a rasterizer with 8 subpixel bits: 2^15 px keeps 256 x 2^15 = 2^23
/// within f32's 24-bit significand, so the snapped coordinate is exact.
pub const CHECK_LATTICE_MAX: f64 = 32768.0;

/// How far (raster px) the exported matrices' composition may put a point from the reference
/// camera's own raster position, in the export's unit test. Derivation: the two computations are
/// ~20 f64 operations each on coordinates below 100 px (the test's image sides), so each is within
/// about gamma(20, U64) x 100 px = 2.2e-13 px; 1e-9 px leaves four orders of margin and is still
/// nine orders below a convention error (a flipped axis or a half-pixel shift moves pixels).
pub const EXPORT_MATRIX_PX: f64 = 1e-9;

/// Relative rounding of an f32 renderer's box filter over `spp` samples (a sum of spp values,
/// the background's share and one division): gamma(spp + 2, U32). It matters only for float
/// outputs (EXR, PFM), whose own storage rounding is one U32. Units: relative to the value.
pub fn check_filter_rel(spp: u32) -> f64 {
    gamma(spp + 2, U32)
}

/// Relative view-depth difference within which two surfaces covering one sample tie for an f32
/// renderer (interpenetrating triangles near their intersection line, BSP fragments near a split
/// line): either may win, and `check` accepts both. Derivation: an f32 depth is the transform of
/// the vertices (12 roundings, as [`FAST_VERTEX_RASTER_REL`]) and the interpolation of 1/w or z
/// across the triangle (barycentric weights, ~8 more, relative to the depth); the two surfaces'
/// errors add: 2 x 20 roundings, doubled for margin, gamma(80, U32) = 4.8e-6. A BSP split moves by
/// [`FAST_BSP_PLANE_EPS_REL`] of the scene, far below that. Units: relative to the view depth.
pub const CHECK_DEPTH_TIE_REL: f64 = gamma(80, U32);

#[cfg(test)]
mod tests {
    use super::*;

    /// [`fast_bary_abs`]'s perspective term: random triangles (view depths with ratio up to 8),
    /// random covered samples and random affine barycentric errors that sum to zero, each at most
    /// e; the perspective-correct barycentrics move by at most e r / (1 - 2 e r). And the factor
    /// is needed: the largest movement found exceeds the affine bound e once r > 1, and comes
    /// within 1% of the bound (so a bound 1% smaller fails).
    #[test]
    fn perspective_barycentric_error_is_within_its_bound() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut unit = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        // Large enough that the second-order term 1 / (1 - 2 e r) matters (1.6%) at r = 8.
        let e = 1e-3;
        let (mut worst_over_e, mut worst_over_bound): (f64, f64) = (0.0, 0.0);
        for round in 0..40_000 {
            let w = [0, 1, 2].map(|_| 1.0 + 7.0 * unit());
            let (lo, hi) = (
                w.iter().copied().fold(f64::MAX, f64::min),
                w.iter().copied().fold(0.0, f64::max),
            );
            let r = hi / lo;
            let q = w.map(|wi| 1.0 / wi);
            // Three samples in eight at a vertex or on an edge, where the extremes are.
            let (mut u, mut v) = (unit(), unit());
            match round % 8 {
                0 => (u, v) = (0.0, 0.0),
                1 => (u, v) = (1.0, 0.0),
                2 => v = 0.0,
                _ => {}
            }
            let (u, v) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            let b = [1.0 - u - v, u, v];
            // Errors at most e that sum to zero: a random point of the hexagon, or one of its
            // corners (a permutation of (e, -e, 0)), where the extremes are.
            let mut eps = if round % 2 == 0 {
                [e, -e, 0.0]
            } else {
                let (s0, s1) = (2.0 * unit() - 1.0, 2.0 * unit() - 1.0);
                let scale = e / s0.abs().max(s1.abs()).max((s0 + s1).abs());
                [s0 * scale, s1 * scale, -(s0 + s1) * scale]
            };
            eps.rotate_left((unit() * 3.0) as usize % 3);
            if unit() < 0.5 {
                eps = eps.map(|v| -v);
            }
            let lambda = |b: [f64; 3]| {
                let qs: f64 = (0..3).map(|j| b[j] * q[j]).sum();
                [0, 1, 2].map(|i| b[i] * q[i] / qs)
            };
            let before = lambda(b);
            let after = lambda([0, 1, 2].map(|i| b[i] + eps[i]));
            let bound = perspective_bary_abs(e, r);
            for i in 0..3 {
                let d = (after[i] - before[i]).abs();
                // The f64 evaluation of the two lambdas: a few ulps of 1.
                assert!(
                    d <= bound + 1e-15,
                    "w {w:?} b {b:?} eps {eps:?}: lambda_{i} moved {d:e}, bound {bound:e}"
                );
                worst_over_e = worst_over_e.max(d / e);
                worst_over_bound = worst_over_bound.max(d / bound);
            }
        }
        assert!(
            worst_over_e > 1.5,
            "the affine bound e was never exceeded ({worst_over_e})"
        );
        assert!(
            worst_over_bound > 0.99,
            "the bound is loose: at most {worst_over_bound} of it"
        );
    }
}
