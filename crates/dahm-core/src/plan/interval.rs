//! Closed intervals of reals, for enclosing a function over a box of its
//! arguments (the 3-RPS certificate, docs/algorithm.md §17.2). Rounding is
//! not directed: the certificate covers it with a relative slack.

use std::f64::consts::FRAC_PI_2;
use std::ops::{Add, Mul, Sub};

/// The interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Iv {
    pub lo: f64,
    pub hi: f64,
}

impl Iv {
    /// The interval between two values, in either order.
    pub(crate) fn span(a: f64, b: f64) -> Self {
        Iv { lo: a.min(b), hi: a.max(b) }
    }
    /// `x ± r`.
    pub(crate) fn around(x: f64, r: f64) -> Self {
        Iv { lo: x - r, hi: x + r }
    }
    /// `k · self`.
    pub(crate) fn scale(self, k: f64) -> Self {
        Iv::span(self.lo * k, self.hi * k)
    }
    /// The midpoint.
    pub(crate) fn mid(self) -> f64 {
        0.5 * (self.lo + self.hi)
    }
    /// The half width.
    pub(crate) fn rad(self) -> f64 {
        0.5 * (self.hi - self.lo)
    }
    /// The largest magnitude.
    pub(crate) fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
    /// sin over an interval inside (0, π), where it is concave with its
    /// top at π/2.
    pub(crate) fn sin_in_half_turn(self) -> Self {
        let (a, b) = (self.lo.sin(), self.hi.sin());
        let top = if self.lo <= FRAC_PI_2 && FRAC_PI_2 <= self.hi { 1.0 } else { a.max(b) };
        Iv { lo: a.min(b), hi: top }
    }
    /// cos over an interval inside (0, π), where it decreases.
    pub(crate) fn cos_in_half_turn(self) -> Self {
        Iv { lo: self.hi.cos(), hi: self.lo.cos() }
    }
}

impl Add for Iv {
    type Output = Iv;
    fn add(self, o: Iv) -> Iv {
        Iv { lo: self.lo + o.lo, hi: self.hi + o.hi }
    }
}

impl Sub for Iv {
    type Output = Iv;
    fn sub(self, o: Iv) -> Iv {
        Iv { lo: self.lo - o.hi, hi: self.hi - o.lo }
    }
}

impl Mul for Iv {
    type Output = Iv;
    fn mul(self, o: Iv) -> Iv {
        let p = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi];
        Iv {
            lo: p.iter().copied().fold(f64::INFINITY, f64::min),
            hi: p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn enclosures_hold_every_value() {
        let mut rng = SplitMix64::new(1);
        let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        for _ in 0..2000 {
            let (x, y) = (Iv::span(u() * 4.0 - 2.0, u() * 4.0 - 2.0), Iv::span(u() * 4.0 - 2.0, u() * 4.0 - 2.0));
            let (a, b) = (x.lo + u() * (x.hi - x.lo), y.lo + u() * (y.hi - y.lo));
            for (v, iv) in [(a * b, x * y), (a + b, x + y), (a - b, x - y), (a * -3.0, x.scale(-3.0))] {
                assert!(iv.lo <= v && v <= iv.hi, "{v} not in {iv:?}");
            }
            let angles = Iv::around(0.1 + u() * 2.9, u() * 0.1);
            let th = angles.lo + u() * (angles.hi - angles.lo);
            let (s, c) = (angles.sin_in_half_turn(), angles.cos_in_half_turn());
            assert!(s.lo <= th.sin() && th.sin() <= s.hi && c.lo <= th.cos() && th.cos() <= c.hi, "{th} in {angles:?}");
        }
    }
}
