//! Double-double arithmetic (about 106 bits): an independent higher-precision evaluation of the
//! illumination model for the stability tests. Error-free transformations after Dekker and Knuth;
//! products with FMA.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// hi + lo with |lo| <= ulp(hi) / 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dd {
    pub hi: f64,
    pub lo: f64,
}

impl Dd {
    pub const fn from(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }

    fn two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        let bb = s - a;
        Dd {
            hi: s,
            lo: (a - (s - bb)) + (b - bb),
        }
    }

    fn quick(a: f64, b: f64) -> Dd {
        let s = a + b;
        Dd {
            hi: s,
            lo: b - (s - a),
        }
    }

    fn two_prod(a: f64, b: f64) -> Dd {
        let p = a * b;
        Dd {
            hi: p,
            lo: a.mul_add(b, -p),
        }
    }

    pub fn sqrt(self) -> Dd {
        if self.hi <= 0.0 {
            return Dd::from(0.0);
        }
        // One Newton step from the f64 root doubles the precision.
        let x = self.hi.sqrt();
        let r = self - Dd::two_prod(x, x);
        Dd::quick(x, r.hi / (2.0 * x))
    }

    pub fn to_f64(self) -> f64 {
        self.hi + self.lo
    }
}

impl Add for Dd {
    type Output = Dd;
    fn add(self, o: Dd) -> Dd {
        let s = Dd::two_sum(self.hi, o.hi);
        let t = Dd::two_sum(self.lo, o.lo);
        let s = Dd::quick(s.hi, s.lo + t.hi);
        Dd::quick(s.hi, s.lo + t.lo)
    }
}

impl Neg for Dd {
    type Output = Dd;
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Sub for Dd {
    type Output = Dd;
    fn sub(self, o: Dd) -> Dd {
        self + -o
    }
}

impl Mul for Dd {
    type Output = Dd;
    fn mul(self, o: Dd) -> Dd {
        let p = Dd::two_prod(self.hi, o.hi);
        Dd::quick(p.hi, p.lo + (self.hi * o.lo + self.lo * o.hi))
    }
}

impl Div for Dd {
    type Output = Dd;
    fn div(self, o: Dd) -> Dd {
        let q1 = self.hi / o.hi;
        let r = self - o * Dd::from(q1);
        let q2 = r.hi / o.hi;
        let r = r - o * Dd::from(q2);
        let q3 = r.hi / o.hi;
        Dd::quick(q1, q2) + Dd::from(q3)
    }
}

/// A 3-vector of double-doubles.
#[derive(Debug, Clone, Copy)]
pub struct V3(pub [Dd; 3]);

impl V3 {
    pub fn from(v: glam::DVec3) -> V3 {
        V3([Dd::from(v.x), Dd::from(v.y), Dd::from(v.z)])
    }
    pub fn minus(self, o: V3) -> V3 {
        V3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
    pub fn plus(self, o: V3) -> V3 {
        V3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
    pub fn scale(self, k: Dd) -> V3 {
        V3([self.0[0] * k, self.0[1] * k, self.0[2] * k])
    }
    pub fn dot(self, o: V3) -> Dd {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    pub fn length(self) -> Dd {
        self.dot(self).sqrt()
    }
    pub fn normalize(self) -> V3 {
        let l = self.length();
        V3([self.0[0] / l, self.0[1] / l, self.0[2] / l])
    }
}

/// `max(0, x)^n` for a double-double x in (0, 1]: exp(n ln x) with ln x = ln1p(x - 1), where
/// x - 1 is exact in double-double, so the only f64 rounding is in ln1p and exp (a few ulps of
/// the result, relative).
pub fn pow(x: Dd, n: f64) -> f64 {
    if x.hi <= 0.0 {
        return 0.0;
    }
    let xm1 = (x - Dd::from(1.0)).to_f64();
    (n * xm1.ln_1p()).exp().min(1.0)
}
