//! The certificate of a 3-RPS switch (docs/algorithm.md §17.2): that the
//! module can be assembled, above its base, on one continuous branch from
//! state a to state b, and how fast it then moves.
//!
//! The leg angles θ solve `f(θ, l) = 0` (the plate's three sides), the legs
//! `l(s)` move linearly, so along a branch `J_θ θ̇ = -J_l l̇`. On a piece
//! `[s0, s1]` a candidate box `Θ = θ_m ± r` around the assembly at the
//! midpoint is certified by interval arithmetic: every Jacobian of the box
//! (legs anywhere in their ranges) has singular values ≥ σ > 0, so `f(·, l)`
//! is one-to-one on Θ and `|θ̇| ≤ ω = |J_l l̇|max / σ`; if `ω·h/2 < r` the
//! branch through θ_m cannot leave Θ on the piece. Neighbouring boxes are
//! chained (one piece's end lies in the next piece's box, where the solution
//! is unique), the first box holds state a and the last state b.

use std::f64::consts::PI;

use nalgebra::Matrix3;

use crate::error::{Error, Result};
use crate::module::rps::{leg_angles, PAIRS};
use crate::plan::interval::Iv;
use crate::plan::profile::{Leaf, Profile, Speeds, Tube};

/// Pieces a switch starts with; a piece that cannot be certified is halved.
const START_PIECES: usize = 32;

/// Halvings of a start piece, and pieces in all, before a switch is
/// declared impossible.
const MAX_DEPTH: u32 = 16;
const MAX_PIECES: usize = 4096;

/// Floating-point rounding in the bound's arithmetic, covered.
const ROUNDING: f64 = 1e-9;

/// A certified piece: the box `theta ± r` holds the branch and the leg
/// angles move at most at `omega` (Euclidean, per unit of s).
#[derive(Debug, Clone, Copy)]
struct Cert {
    theta: [f64; 3],
    r: f64,
    omega: f64,
}

/// The module's circumradii, the legs at s = 0 and s = 1.
#[derive(Debug, Clone, Copy)]
struct Switch {
    a: f64,
    b: f64,
    la: [f64; 3],
    lb: [f64; 3],
}

impl Switch {
    fn legs(&self, s: f64) -> [f64; 3] {
        [0, 1, 2].map(|i| (1.0 - s) * self.la[i] + s * self.lb[i])
    }
    fn rate(&self) -> [f64; 3] {
        [0, 1, 2].map(|i| self.lb[i] - self.la[i])
    }

    /// Enclosures of J_θ and of J_l·l̇ over leg angles `theta` and legs `l`
    /// (closed forms of docs/algorithm.md §17.2; the radials are 120° apart).
    fn jacobians(&self, theta: [Iv; 3], l: [Iv; 3]) -> ([[Iv; 3]; 3], [Iv; 3]) {
        let s = theta.map(Iv::sin_in_half_turn);
        let c = theta.map(Iv::cos_in_half_turn);
        let rate = self.rate();
        let a15 = 1.5 * self.a;
        let zero = Iv { lo: 0.0, hi: 0.0 };
        // (B_i - B_k)·∂B_i/∂θ_i / l_i and (B_i - B_k)·∂B_i/∂l_i.
        let g = |i: usize, k: usize| s[i].scale(-a15) - (l[k] * s[i] * c[k]).scale(0.5) - l[k] * c[i] * s[k];
        let h = |i: usize, k: usize| c[i].scale(a15) + l[i] + (l[k] * c[k] * c[i]).scale(0.5) - l[k] * s[k] * s[i];
        let mut jac = [[zero; 3]; 3];
        let mut v = [zero; 3];
        for (row, &(i, k)) in PAIRS.iter().enumerate() {
            jac[row][i] = (l[i] * g(i, k)).scale(2.0);
            jac[row][k] = (l[k] * g(k, i)).scale(2.0);
            v[row] = (h(i, k).scale(rate[i]) + h(k, i).scale(rate[k])).scale(2.0);
        }
        (jac, v)
    }

    /// Certifies the piece `[s0, s1]`, or None.
    fn certify(&self, s0: f64, s1: f64) -> Option<Cert> {
        let (h, sm) = (s1 - s0, 0.5 * (s0 + s1));
        let theta = leg_angles(self.a, self.b, self.legs(sm)).ok()?;
        let point = |x: f64| Iv { lo: x, hi: x };
        let (jac, v) = self.jacobians(theta.map(point), self.legs(sm).map(point));
        let m = Matrix3::from_fn(|i, j| jac[i][j].mid());
        let guess = m.lu().solve(&nalgebra::Vector3::from_fn(|i, _| v[i].mid()))?.norm();
        let ends = [self.legs(s0), self.legs(s1)];
        let l = [0, 1, 2].map(|i| Iv::span(ends[0][i], ends[1][i]));
        // The box must hold the branch over the piece (ω·h/2 < r) and the
        // neighbours' ends (about ω·h away): r ≥ 2·ω·h, ω itself growing
        // with the box, is sought by a few fixed-point steps.
        let mut r = (2.0 * guess * h).max(1e-12);
        for _ in 0..6 {
            if theta.iter().any(|&t| !(t - r > 0.0 && t + r < PI)) {
                return None; // the plate would reach the base's plane
            }
            let (jac, v) = self.jacobians(theta.map(|t| Iv::around(t, r)), l);
            let mid = Matrix3::from_fn(|i, j| jac[i][j].mid());
            let spread = (0..9).map(|n| jac[n / 3][n % 3].rad().powi(2)).sum::<f64>().sqrt();
            let sigma = mid.singular_values().min() - spread - ROUNDING * mid.norm();
            if !(sigma > 0.0) {
                return None;
            }
            let omega = v.iter().map(|x| x.mag().powi(2)).sum::<f64>().sqrt() / sigma * (1.0 + ROUNDING);
            if 2.0 * omega * h <= r {
                return Some(Cert { theta, r, omega });
            }
            r = 2.2 * omega * h;
        }
        None
    }

    /// The speeds on a certified piece (docs/algorithm.md §17.2): corner B_i
    /// moves at `sqrt(l_i²θ̇_i² + l̇_i²)`, the centroid at their mean, the
    /// plate (circumradius b) turns at most at `sqrt(2/3 · Σ|Ḃ_i|²)/b`.
    fn speeds(&self, cert: &Cert, s0: f64, s1: f64) -> Speeds {
        let ends = [self.legs(s0), self.legs(s1)];
        let top = [0, 1, 2].map(|i| ends[0][i].max(ends[1][i]));
        let rate = self.rate().map(f64::abs);
        let w = cert.omega;
        let longest = top.iter().fold(0.0f64, |m, &x| m.max(x));
        let grow = 1.0 + ROUNDING;
        let legs = top.iter().map(|x| x * x).sum::<f64>().sqrt();
        let moved = rate.iter().map(|x| x * x).sum::<f64>();
        Speeds {
            origin: (legs * w + rate.iter().sum::<f64>()) / 3.0 * grow,
            angle: ((2.0 / 3.0) * (longest * longest * w * w + moved)).sqrt() / self.b * grow,
            corners: (0..3).map(|i| (top[i] * top[i] * w * w + rate[i] * rate[i]).sqrt()).fold(0.0, f64::max) * grow,
        }
    }
}

fn apart(x: &[f64; 3], y: &[f64; 3]) -> f64 {
    (0..3).map(|i| (x[i] - y[i]).abs()).fold(0.0, f64::max)
}

/// Whether the branch of piece `p` (width `hp`) at its end is the branch of
/// the next piece `q` (width `hq`): it lies in q's box, where the solution is
/// unique (or the other way round).
fn chained(p: &Cert, hp: f64, q: &Cert, hq: f64) -> bool {
    let gap = apart(&p.theta, &q.theta);
    gap + p.omega * hp / 2.0 <= q.r || gap + q.omega * hq / 2.0 <= p.r
}

/// The certified profile of the switch of a 3-RPS module (circumradii `a`,
/// `b`) from legs `la` to legs `lb`, or the reason it is impossible.
pub(crate) fn profile(a: f64, b: f64, la: [f64; 3], lb: [f64; 3]) -> Result<Profile> {
    let sw = Switch { a, b, la, lb };
    let ends = [leg_angles(a, b, la)?, leg_angles(a, b, lb)?];
    let fail = |s: f64| {
        Error::Geometry(format!(
            "3-RPS: the switch from legs {la:?} to {lb:?} cannot be certified near s = {s:.4}: the plate \
             comes too close to a singular assembly or to the base (a = {a}, b = {b})"
        ))
    };
    // Pieces (s0, s1, depth) with their certificates once found.
    let mut pieces: Vec<(f64, f64, u32, Option<Cert>)> = (0..START_PIECES)
        .map(|k| (k as f64 / START_PIECES as f64, (k + 1) as f64 / START_PIECES as f64, 0, None))
        .collect();
    loop {
        crate::interrupt::check()?;
        for piece in pieces.iter_mut().filter(|p| p.3.is_none()) {
            piece.3 = sw.certify(piece.0, piece.1);
        }
        // Pieces to halve: uncertified ones, both sides of a broken chain, an end that misses its state.
        let mut split = vec![false; pieces.len()];
        for (k, p) in pieces.iter().enumerate() {
            match &p.3 {
                None => split[k] = true,
                Some(c) => {
                    if k + 1 < pieces.len() {
                        if let Some(d) = &pieces[k + 1].3 {
                            if !chained(c, p.1 - p.0, d, pieces[k + 1].1 - pieces[k + 1].0) {
                                (split[k], split[k + 1]) = (true, true);
                            }
                        }
                    }
                    let state = if k == 0 {
                        Some(&ends[0])
                    } else if k + 1 == pieces.len() {
                        Some(&ends[1])
                    } else {
                        None
                    };
                    if state.is_some_and(|t| apart(t, &c.theta) > c.r) {
                        split[k] = true;
                    }
                }
            }
        }
        if !split.contains(&true) {
            break;
        }
        let mut next = Vec::with_capacity(pieces.len() + 8);
        for (p, halve) in pieces.into_iter().zip(split) {
            if !halve {
                next.push(p);
                continue;
            }
            if p.2 >= MAX_DEPTH || next.len() + 2 > MAX_PIECES {
                return Err(fail(0.5 * (p.0 + p.1)));
            }
            let mid = 0.5 * (p.0 + p.1);
            next.push((p.0, mid, p.2 + 1, None));
            next.push((mid, p.1, p.2 + 1, None));
        }
        pieces = next;
    }
    // Once no piece is split, every piece is certified.
    let leaves = pieces
        .iter()
        .map(|&(s0, s1, _, cert)| {
            let cert = cert.ok_or_else(|| fail(s0))?;
            Ok(Leaf {
                s0,
                s1,
                speeds: sw.speeds(&cert, s0, s1),
                tube: Some(Tube { centre: cert.theta, radius: cert.r }),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Profile::new(leaves))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closed_form_jacobians_match_finite_differences() {
        let sw = Switch { a: 0.05, b: 0.045, la: [0.05, 0.07, 0.06], lb: [0.075, 0.05, 0.065] };
        let l = sw.legs(0.3);
        let theta = leg_angles(sw.a, sw.b, l).unwrap();
        let f = |t: [f64; 3], l: [f64; 3]| {
            let p = |i: usize| {
                let phi = 2.0 * PI * i as f64 / 3.0;
                let r = sw.a + l[i] * t[i].cos();
                nalgebra::Vector3::new(r * phi.cos(), r * phi.sin(), l[i] * t[i].sin())
            };
            PAIRS.map(|(i, k)| (p(i) - p(k)).norm_squared() - 3.0 * sw.b * sw.b)
        };
        let point = |x: f64| Iv { lo: x, hi: x };
        let (jac, v) = sw.jacobians(theta.map(point), l.map(point));
        let e = 1e-7;
        for j in 0..3 {
            let mut t = theta;
            t[j] += e;
            let (up, at) = (f(t, l), f(theta, l));
            for row in 0..3 {
                let fd = (up[row] - at[row]) / e;
                assert!((fd - jac[row][j].mid()).abs() < 1e-6 * jac[row][j].mid().abs().max(1e-3), "{row} {j}");
            }
        }
        let (later, now) = (f(theta, sw.legs(0.3 + e)), f(theta, l));
        for row in 0..3 {
            let fd = (later[row] - now[row]) / e;
            assert!((fd - v[row].mid()).abs() < 1e-6 * v[row].mid().abs().max(1e-3), "{row}");
        }
    }

    #[test]
    fn the_paper_switches_are_certified() {
        let s = [1.0 / 20.0, 1.5 / 20.0];
        assert!(profile(0.05, 0.05, [s[0]; 3], [s[1]; 3]).is_ok());
        assert!(profile(0.05, 0.05, [s[0], s[0], s[1]], [s[1], s[1], s[0]]).is_ok());
    }
}
