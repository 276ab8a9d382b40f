//! Eight lanes at a time: the value types the rasterizer and the shading kernels compute with.
//!
//! [`F8`] (eight f32), [`I8`] (eight i64, for the integer edge functions) and [`M8`] (a lane mask)
//! are plain arrays with lane-wise operations written as simple loops. The float, mask and vector
//! types are generic in their lane count ([`Fx`], [`Mx`], [`Vx`]; `F8` is `Fx<8>`), so that the
//! shading kernel can also run 16 lanes at once (two registers per value). They are compiled twice:
//! once inside a `#[target_feature(enable = "avx2,fma")]` function, where LLVM turns each loop into
//! one 256-bit instruction, and once for the baseline target (the portable fallback).
//! [`Isa::detect`] picks one at run time. Both builds perform the same IEEE operations in the same
//! order (Rust never contracts `a * b + c` into an FMA), so the two paths give bit-identical
//! images; the tests check this.
//!
//! `pow` is not a libm call (which would not vectorise). An integer exponent up to
//! [`INT_POW_MAX`] (the common case: the fixtures use n = 5 to 40) is raised by repeated
//! squaring, at most 13 multiplications (n = 127); any other exponent by `exp2(n log2 x)` with
//! polynomials accurate to a few f32 ulps. Both error bounds are derived in
//! `crate::tolerance::fast_pow_rel`.

// Lane-wise loops index several arrays in step; that form is what LLVM vectorises cleanly.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

pub const LANES: usize = 8;

/// The largest exponent that [`Fx::clamped_pow`] raises by repeated squaring. Its relative error
/// there is at most (n - 1) u to first order (`crate::tolerance::fast_pow_rel`), 127u at this n,
/// against 10u + 10 ln 2 |n log2 x| u for exp2(n log2 x) (the same function); both are small
/// beside the error x^n inherits from its base, n times the base's (the exponent's own factor in
/// `crate::tolerance::fast_eval_abs`).
pub const INT_POW_MAX: u32 = 128;

/// `Some(n)` when [`Fx::clamped_pow`] raises to the exponent `n` by repeated squaring: an
/// integer in 0..=[`INT_POW_MAX`].
#[inline(always)]
pub fn int_exponent(n: f32) -> Option<u32> {
    (n >= 0.0 && n <= INT_POW_MAX as f32 && n == n.trunc()).then_some(n as u32)
}

/// The multiplications [`Fx::clamped_pow`] performs for the integer exponent `e`: one squaring
/// per bit after the highest (floor(log2 e)) and one product per set bit (popcount(e)).
pub fn squaring_multiplications(e: u32) -> u32 {
    (u32::BITS - e.leading_zeros()).saturating_sub(1) + e.count_ones()
}

/// N f32 lanes ([`F8`]: eight, one AVX2 register).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Fx<const N: usize>(pub [f32; N]);

/// N lane masks: all ones (true) or zero (false).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct Mx<const N: usize>(pub [i32; N]);

/// Eight f32 lanes.
pub type F8 = Fx<LANES>;
/// Eight lane masks.
pub type M8 = Mx<LANES>;
/// Three [`Fx`]: a vector per lane.
pub type V8 = Vx<LANES>;

/// Eight i32 lanes (edge-function values known to be below 2^30 in magnitude).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct J8(pub [i32; LANES]);

impl J8 {
    /// `base + i * step` in lane i (the caller guarantees no overflow).
    #[inline(always)]
    pub fn ramp(base: i32, step: i32) -> J8 {
        let mut r = [0; LANES];
        for (i, v) in r.iter_mut().enumerate() {
            *v = base + i as i32 * step;
        }
        J8(r)
    }

    #[inline(always)]
    pub fn splat(v: i32) -> J8 {
        J8([v; LANES])
    }

    /// Lanes >= 0.
    #[inline(always)]
    pub fn non_negative(self) -> M8 {
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = !(self.0[i] >> 31);
        }
        Mx(r)
    }
}

/// Eight i64 lanes (edge-function values).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(64))]
pub struct I8(pub [i64; LANES]);

macro_rules! lanewise {
    ($t:ident, $tr:ident, $f:ident, $op:tt) => {
        impl $tr for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: $t) -> $t {
                let mut r = self.0;
                for i in 0..LANES {
                    r[i] = self.0[i] $op o.0[i];
                }
                $t(r)
            }
        }
    };
}
macro_rules! lanewise_n {
    ($t:ident, $tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for $t<N> {
            type Output = $t<N>;
            #[inline(always)]
            fn $f(self, o: $t<N>) -> $t<N> {
                let mut r = self.0;
                for i in 0..N {
                    r[i] = self.0[i] $op o.0[i];
                }
                $t(r)
            }
        }
    };
}
lanewise_n!(Fx, Add, add, +);
lanewise_n!(Fx, Sub, sub, -);
lanewise_n!(Fx, Mul, mul, *);
lanewise_n!(Fx, Div, div, /);
lanewise!(I8, Add, add, +);
lanewise!(J8, Add, add, +);
lanewise_n!(Mx, BitAnd, bitand, &);
lanewise_n!(Mx, BitOr, bitor, |);

impl<const N: usize> Neg for Fx<N> {
    type Output = Fx<N>;
    #[inline(always)]
    fn neg(self) -> Fx<N> {
        let mut r = self.0;
        for v in &mut r {
            *v = -*v;
        }
        Fx(r)
    }
}

impl<const N: usize> Not for Mx<N> {
    type Output = Mx<N>;
    #[inline(always)]
    fn not(self) -> Mx<N> {
        let mut r = self.0;
        for v in &mut r {
            *v = !*v;
        }
        Mx(r)
    }
}

#[inline(always)]
fn mask(b: bool) -> i32 {
    -(b as i32)
}

impl<const N: usize> Mx<N> {
    pub const NONE: Self = Mx([0; N]);
    pub const ALL: Self = Mx([-1; N]);

    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }

    #[inline(always)]
    pub fn all(self) -> bool {
        self.0.iter().fold(-1, |a, &b| a & b) == -1
    }

    /// Bit i set where lane i is (a `movemask`): the sign bit of each lane.
    ///
    /// On x86_64 four lanes at a time by SSE2's `movmskps` (part of the baseline, so legal in
    /// the portable build too). Written as a loop of shifts, LLVM reduced the lanes through a
    /// tree of compares, shuffles and ors, about a dozen instructions per call (`perf annotate`).
    #[inline(always)]
    pub fn bits(self) -> u32 {
        #[cfg(target_arch = "x86_64")]
        if N.is_multiple_of(4) {
            use std::arch::x86_64::{_mm_castsi128_ps, _mm_loadu_si128, _mm_movemask_ps};
            let mut b = 0;
            for c in 0..N / 4 {
                // SAFETY: SSE2 is part of x86_64; lanes 4c..4c + 4 are in bounds (N is a
                // multiple of 4) and the load is unaligned.
                let m = unsafe {
                    _mm_movemask_ps(_mm_castsi128_ps(_mm_loadu_si128(
                        self.0.as_ptr().add(4 * c).cast(),
                    )))
                };
                b |= (m as u32) << (4 * c);
            }
            return b;
        }
        let mut b = 0;
        for i in 0..N {
            b |= ((self.0[i] as u32) >> 31) << i;
        }
        b
    }

    #[inline(always)]
    pub fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }

    /// The first `n` lanes set.
    #[inline(always)]
    pub fn first(n: usize) -> Self {
        let mut r = [0; N];
        for (i, v) in r.iter_mut().enumerate() {
            *v = mask(i < n);
        }
        Mx(r)
    }
}

impl I8 {
    /// `base + i * step` in lane i.
    #[inline(always)]
    pub fn ramp(base: i64, step: i64) -> I8 {
        let mut r = [0; LANES];
        for (i, v) in r.iter_mut().enumerate() {
            *v = base + i as i64 * step;
        }
        I8(r)
    }

    #[inline(always)]
    pub fn splat(v: i64) -> I8 {
        I8([v; LANES])
    }

    /// Lanes >= 0.
    #[inline(always)]
    pub fn non_negative(self) -> M8 {
        // Computed on the high halves so that it vectorises to a 32-bit sign test.
        let mut r = [0; LANES];
        for i in 0..LANES {
            r[i] = !((self.0[i] >> 32) as i32) >> 31;
        }
        Mx(r)
    }
}

impl<const N: usize> Fx<N> {
    pub const ZERO: Self = Fx([0.0; N]);
    pub const ONE: Self = Fx([1.0; N]);

    #[inline(always)]
    pub fn splat(v: f32) -> Self {
        Fx([v; N])
    }

    /// `base + i * step` in lane i (i = 0..8, computed exactly as `base + (i as f32) * step`).
    #[inline(always)]
    pub fn ramp(base: f32, step: f32) -> Self {
        let mut r = [0.0; N];
        for (i, v) in r.iter_mut().enumerate() {
            *v = base + i as f32 * step;
        }
        Fx(r)
    }

    #[inline(always)]
    pub fn sqrt(self) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = v.sqrt();
        }
        Fx(r)
    }

    /// Lane-wise `if a < b { a } else { b }` (never NaN here: inputs are finite).
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        let mut r = self.0;
        for i in 0..N {
            r[i] = if self.0[i] < o.0[i] {
                self.0[i]
            } else {
                o.0[i]
            };
        }
        Fx(r)
    }

    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        let mut r = self.0;
        for i in 0..N {
            r[i] = if self.0[i] > o.0[i] {
                self.0[i]
            } else {
                o.0[i]
            };
        }
        Fx(r)
    }

    #[inline(always)]
    pub fn eq(self, o: Self) -> Mx<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = mask(self.0[i] == o.0[i]);
        }
        Mx(r)
    }

    #[inline(always)]
    pub fn gt(self, o: Self) -> Mx<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = mask(self.0[i] > o.0[i]);
        }
        Mx(r)
    }

    #[inline(always)]
    pub fn lt(self, o: Self) -> Mx<N> {
        o.gt(self)
    }

    /// Lane-wise `if m { self } else { other }`.
    #[inline(always)]
    pub fn select(m: Mx<N>, a: Self, b: Self) -> Self {
        let mut r = b.0;
        for i in 0..N {
            // Bit-blend so that LLVM emits a blend rather than branches.
            let ab = a.0[i].to_bits();
            let bb = b.0[i].to_bits();
            let mm = m.0[i] as u32;
            r[i] = f32::from_bits((ab & mm) | (bb & !mm));
        }
        Fx(r)
    }

    /// `max(0, x)^n` with the base capped at 1, 0 for x <= 0 whatever n
    /// (docs/conventions.md#illumination: no 0^0 = 1 at the clamp). For an integer n up to
    /// [`INT_POW_MAX`] ([`int_exponent`]) by repeated squaring; otherwise as exp2(n log2 x), where
    /// values below 2^-126 flush to 0.
    ///
    /// Squaring takes floor(log2 n) + popcount(n) multiplications ([`squaring_multiplications`])
    /// where log2 and exp2 take about fifty lane operations, one of them a division (counted in
    /// their code below), which makes Phong frames of the benchmark spheres (n = 20 and 32)
    /// faster (`benches/README.md`). The branch is on a per-material
    /// constant, the same for every lane and call.
    #[inline(always)]
    pub fn clamped_pow(self, n: f32) -> Self {
        let pos = self.gt(Self::ZERO);
        let x = self.min(Self::ONE);
        let x = Self::select(pos, x, Self::ONE);
        if let Some(mut e) = int_exponent(n) {
            // Right to left: b runs through x, x^2, x^4, ...; r gathers the powers of n's set
            // bits. r starts at 1, so its first product is exact.
            let mut b = x;
            let mut r = Self::ONE;
            while e > 0 {
                if e & 1 != 0 {
                    r = r * b;
                }
                e >>= 1;
                if e > 0 {
                    b = b * b;
                }
            }
            return Self::select(pos, r, Self::ZERO);
        }
        let y = x.log2() * Self::splat(n);
        Self::select(pos, y.exp2(), Self::ZERO)
    }

    /// log2 for x in (0, 1] (normal numbers; subnormals are treated as 2^-126, whose result
    /// after exp2 is 0 anyway). m in [sqrt(1/2), sqrt(2)), t = (m - 1) / (m + 1),
    /// ln m = 2 (t + t^3/3 + t^5/5 + t^7/7 + t^9/9): |t| <= 0.1716, truncation < 3e-10.
    #[inline(always)]
    pub fn log2(self) -> Self {
        // Written as one lane-wise op per loop, with signed integer compares only (the inputs
        // are positive, so their bits are positive as i32), so that each loop is one vector
        // instruction: a single loop holding the whole computation was left scalar by LLVM.
        let mut bits = [0i32; N];
        for i in 0..N {
            bits[i] = (self.0[i].to_bits() as i32).max(0x0080_0000);
        }
        let mut e = [0i32; N];
        let mut mb = [0i32; N];
        for i in 0..N {
            // m >= sqrt(2): halve it (exponent bits 127 -> 126) and bump e.
            let m = (bits[i] & 0x007f_ffff) | 0x3f80_0000;
            let big = (m > 0x3fb5_04f3) as i32;
            e[i] = ((bits[i] >> 23) & 0xff) - 127 + big;
            mb[i] = m - (big << 23);
        }
        let mut r = [0.0; N];
        for i in 0..N {
            let m = f32::from_bits(mb[i] as u32);
            let t = (m - 1.0) / (m + 1.0);
            let t2 = t * t;
            let p = 1.0 / 9.0;
            let p = p * t2 + 1.0 / 7.0;
            let p = p * t2 + 1.0 / 5.0;
            let p = p * t2 + 1.0 / 3.0;
            let p = p * t2 + 1.0;
            let ln_m = 2.0 * t * p;
            r[i] = e[i] as f32 + ln_m * std::f32::consts::LOG2_E;
        }
        Fx(r)
    }

    /// 2^y for y <= 0 (y < -126 gives 0): 2^k 2^f with k = round(y), f in [-1/2, 1/2],
    /// 2^f = e^g, g = f ln 2, |g| <= 0.347, Taylor to g^7 (truncation < 5e-9).
    #[inline(always)]
    pub fn exp2(self) -> Self {
        let mut k = [0.0f32; N];
        for i in 0..N {
            let y = self.0[i].max(-127.0);
            k[i] = (y - 0.5).floor() + 1.0; // round half up, k in [-127, 0]
        }
        let mut r = [0.0; N];
        for i in 0..N {
            let y = self.0[i].max(-127.0);
            let g = (y - k[i]) * std::f32::consts::LN_2;
            let p = 1.0 / 5040.0;
            let p = p * g + 1.0 / 720.0;
            let p = p * g + 1.0 / 120.0;
            let p = p * g + 1.0 / 24.0;
            let p = p * g + 1.0 / 6.0;
            let p = p * g + 0.5;
            let p = p * g + 1.0;
            let p = p * g + 1.0;
            // 2^k from the bits of the integer k + 127 in [0, 127] (2^23 + m holds m in its low
            // mantissa bits exactly), with no float-to-int cast: 0 for k = -127, which is below
            // f32's normal range (the result is flushed to 0).
            let m = (k[i] + (8_388_608.0 + 127.0)).to_bits() & 0xff;
            r[i] = p * f32::from_bits(m << 23);
        }
        Fx(r)
    }

    /// Lane-wise: infinite or NaN (all exponent bits set).
    #[inline(always)]
    pub fn non_finite(self) -> Mx<N> {
        let mut r = [0; N];
        for i in 0..N {
            r[i] = mask(self.0[i].to_bits() & 0x7f80_0000 == 0x7f80_0000);
        }
        Mx(r)
    }

    #[inline(always)]
    pub fn lane(self, i: usize) -> f32 {
        self.0[i]
    }
}

/// Three [`Fx`]: a vector per lane.
#[derive(Clone, Copy, Debug)]
pub struct Vx<const N: usize> {
    pub x: Fx<N>,
    pub y: Fx<N>,
    pub z: Fx<N>,
}

impl<const N: usize> Vx<N> {
    #[inline(always)]
    pub fn splat(v: [f32; 3]) -> Self {
        Vx {
            x: Fx::splat(v[0]),
            y: Fx::splat(v[1]),
            z: Fx::splat(v[2]),
        }
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> Fx<N> {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub fn scale(self, s: Fx<N>) -> Self {
        Vx {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    #[inline(always)]
    pub fn minus(self, o: Self) -> Self {
        Vx {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    #[inline(always)]
    pub fn plus(self, o: Self) -> Self {
        Vx {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
    #[inline(always)]
    pub fn negated(self) -> Self {
        Vx {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
    #[inline(always)]
    pub fn select(m: Mx<N>, a: Self, b: Self) -> Self {
        Vx {
            x: Fx::select(m, a.x, b.x),
            y: Fx::select(m, a.y, b.y),
            z: Fx::select(m, a.z, b.z),
        }
    }
    /// (v / |v|, |v| > 0): zero-length lanes give the zero vector and a false mask.
    #[inline(always)]
    pub fn normalize(self) -> (Self, Mx<N>) {
        let len = self.dot(self).sqrt();
        let ok = len.gt(Fx::ZERO);
        let inv = Fx::select(ok, Fx::ONE / len, Fx::ZERO);
        (self.scale(inv), ok)
    }
}

/// The instruction set the hot loops were compiled for, chosen at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// x86-64 AVX2 + FMA: 256-bit lanes.
    Avx2,
    /// The baseline target (SSE2 on x86-64): the same code, narrower instructions.
    Portable,
}

impl Isa {
    /// AVX2 + FMA when the CPU has them, else portable.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }

    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx2 => "AVX2+FMA (8 lanes in one 256-bit register)",
            Isa::Portable => "portable (8 lanes as baseline vector code)",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bit i of `bits` is the sign bit of lane i, for any lane values (not only the 0 / -1 of
    /// a mask), in the movmskps path (8 and 16 lanes) and the loop (3 lanes).
    #[test]
    fn bits_are_the_lanes_sign_bits() {
        fn check<const N: usize>(lanes: [i32; N]) {
            let mut want = 0u32;
            for (i, &v) in lanes.iter().enumerate() {
                if v < 0 {
                    want |= 1 << i;
                }
            }
            assert_eq!(Mx(lanes).bits(), want, "lanes {lanes:?}");
        }
        // Random lane values of any bits (a small xorshift), then every mask pattern of eight
        // lanes, then the extremes.
        let mut x = 0x9e37_79b9u32;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x as i32
        };
        for _ in 0..4096 {
            check::<8>(std::array::from_fn(|_| next()));
            check::<16>(std::array::from_fn(|_| next()));
            check::<3>(std::array::from_fn(|_| next()));
        }
        for pattern in 0..256u32 {
            check::<8>(std::array::from_fn(|i| -((pattern >> i & 1) as i32)));
        }
        check::<8>([i32::MIN, i32::MAX, 0, -1, 1, i32::MIN + 1, -2, 2]);
    }

    #[test]
    fn pow_matches_powf_within_its_bound() {
        // tolerance::fast_pow_abs's derivation, checked against f64 powf over a grid of bases and
        // exponents (the bound must hold everywhere, and the error must not be zero everywhere).
        let mut worst = 0.0f64;
        // Integer exponents up to INT_POW_MAX go by squaring (0 to 128 here, 127 with all seven
        // bits set), the others by exp2 (0.5, 7.3, 20.5, 129, 1000).
        for &n in &[
            0.0f32, 0.5, 1.0, 2.0, 7.3, 10.0, 20.0, 20.5, 50.0, 127.0, 128.0, 129.0, 1000.0,
        ] {
            for k in 0..=2000 {
                let x = k as f32 / 2000.0;
                let got = F8::splat(x).clamped_pow(n).lane(0) as f64;
                let want = if x > 0.0 {
                    (x as f64).powf(n as f64)
                } else {
                    0.0
                };
                let bound = crate::tolerance::fast_pow_abs(want, n as f64);
                let err = (got - want).abs();
                worst = worst.max(err / bound.max(f64::MIN_POSITIVE));
                assert!(
                    err <= bound,
                    "pow({x}, {n}): expected {want}, got {got}, difference {err:e}, bound {bound:e}"
                );
            }
        }
        assert!(worst > 0.0);
    }

    #[test]
    fn integer_exponents_up_to_the_cap_go_by_squaring() {
        for (n, want) in [
            (0.0f32, Some(0)),
            (1.0, Some(1)),
            (20.0, Some(20)),
            (128.0, Some(128)),
            (128.5, None),
            (129.0, None),
            (7.3, None),
            (-1.0, None),
            (f32::INFINITY, None),
            (f32::NAN, None),
        ] {
            assert_eq!(int_exponent(n), want, "n = {n}");
        }
        // The squaring path's exact cases: 1^n = 1, x^0 = 1 and x^1 = x for x in (0, 1], and
        // 0 for a base <= 0 (docs/conventions.md#illumination) whatever n, as on the exp2 path.
        let x = Fx([1.0, 0.37, 0.5, 1e-3, 0.0, -0.2, 2.0, f32::NAN]);
        assert_eq!(
            x.clamped_pow(0.0).0,
            [1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0]
        );
        assert_eq!(
            x.clamped_pow(1.0).0,
            [1.0, 0.37, 0.5, 1e-3, 0.0, 0.0, 1.0, 0.0]
        );
        // The chain's length, as `--explain` reports it and tolerance::fast_pow_rel's subnormal
        // term counts it: 6 for n = 20 (0b10100), at most 13 up to the cap (n = 127).
        assert_eq!(squaring_multiplications(20), 6);
        assert_eq!(squaring_multiplications(0), 0);
        let longest = (0..=INT_POW_MAX).max_by_key(|&e| squaring_multiplications(e));
        assert_eq!(longest.map(squaring_multiplications), Some(13));
        assert_eq!(longest, Some(127));
        let p = x.clamped_pow(20.0).0;
        assert_eq!(
            [p[0], p[2], p[4], p[5], p[6], p[7]],
            [1.0, 2f32.powi(-20), 0.0, 0.0, 1.0, 0.0]
        );
    }

    #[test]
    fn narrow_edge_sign_test_and_movemask_are_exact() {
        let v = J8([i32::MIN, -(1 << 30), -1, 0, 1, 1 << 30, i32::MAX, -7]);
        let m = v.non_negative();
        let want = [false, false, false, true, true, true, true, false];
        for i in 0..LANES {
            assert_eq!(m.lane(i), want[i], "lane {i}: {}", v.0[i]);
        }
        assert_eq!(m.bits(), 0b0111_1000);
        assert_eq!(J8::ramp(-3, 2).0, [-3, -1, 1, 3, 5, 7, 9, 11]);
    }

    #[test]
    fn edge_sign_test_is_exact_at_the_boundaries() {
        let v = I8([
            i64::MIN,
            -(1 << 40),
            -1,
            0,
            1,
            1 << 40,
            i64::MAX,
            -(1 << 32),
        ]);
        let m = v.non_negative();
        let want = [false, false, false, true, true, true, true, false];
        for i in 0..LANES {
            assert_eq!(m.lane(i), want[i], "lane {i}: {}", v.0[i]);
        }
    }
}
