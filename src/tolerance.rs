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

// ---- fast path --------------------------------------------------------------------------------

// ---- image comparison -------------------------------------------------------------------------

// ---- grading ----------------------------------------------------------------------------------

// ---- cross-renderer fixtures ------------------------------------------------------------------
