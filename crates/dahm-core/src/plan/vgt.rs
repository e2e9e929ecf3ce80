//! How fast a VGT module moves during a switch (docs/algorithm.md §17.2).
//!
//! Every side of triangles ABC (w, AC, BC) and ACD (AC, AD, w) is a length
//! linear in s, so each of Heron's four factors `(p+q+r)(-p+q+r)(p-q+r)(p+q-r)`
//! is linear in s: positive at both ends of a piece, it is positive on all of
//! it. That proves the module assembles throughout a switch between two valid
//! states, and bounds the sines of the angles at C and D from below, which
//! bound the speeds of C and D: C is on two circles whose radii move at the
//! actuators' rates, `|dC/ds|² = (ṙ₁² + ṙ₂² - 2ṙ₁ṙ₂ cos γ)/sin² γ`.

use crate::error::{Error, Result};
use crate::plan::profile::{Leaf, Profile, Speeds};

/// Pieces of a VGT switch's profile: its bounds are evaluated per piece.
const PIECES: usize = 64;

/// Floating-point rounding in the bound's arithmetic, covered.
const ROUNDING: f64 = 1e-9;

/// The least value of each of Heron's factors of a triangle whose sides are
/// `sides(s)` (linear in s) over `[s0, s1]`, multiplied: 16·area² is at
/// least this on the piece.
fn heron_low(sides: impl Fn(f64) -> [f64; 3], s0: f64, s1: f64) -> f64 {
    let factors = |s: f64| {
        let [p, q, r] = sides(s);
        [p + q + r, -p + q + r, p - q + r, p + q - r]
    };
    let (a, b) = (factors(s0), factors(s1));
    let low = [0, 1, 2, 3].map(|k| a[k].min(b[k]));
    // A factor that is not positive somewhere: the triangle flattens (or NaN).
    if low.iter().all(|&f| f > 0.0) {
        low.iter().product()
    } else {
        0.0
    }
}

/// The speeds of the module's C from the rates of its two circles' radii
/// (`x1`, `x2`), the sine of the angle between them at least `sin`.
fn two_circles(x1: f64, x2: f64, sin: f64) -> f64 {
    let cos = (1.0 - sin * sin).max(0.0).sqrt();
    (x1 * x1 + x2 * x2 + 2.0 * (x1 * x2).abs() * cos).sqrt() / sin
}

/// Bounds on the speeds of a VGT module of fixed links `w` whose actuators
/// (AD, AC, BC) move linearly from `la` (s = 0) to `lb` (s = 1), over `[s0, s1]`.
pub(crate) fn speeds(w: f64, la: [f64; 3], lb: [f64; 3], s0: f64, s1: f64) -> Result<Speeds> {
    let at = |s: f64| [0, 1, 2].map(|i| (1.0 - s) * la[i] + s * lb[i]);
    let top = |i: usize| at(s0)[i].max(at(s1)[i]);
    let [rad, rac, rbc] = [0, 1, 2].map(|i| (lb[i] - la[i]).abs());
    let abc = heron_low(|s| [w, at(s)[1], at(s)[2]], s0, s1);
    let acd = heron_low(|s| [at(s)[1], at(s)[0], w], s0, s1);
    if !(abc > 0.0 && acd > 0.0) {
        return Err(Error::Geometry(format!(
            "VGT: the lengths cannot close triangle {} during the switch (sides {:?} to {:?})",
            if abc > 0.0 { "ACD" } else { "ABC" },
            la,
            lb
        )));
    }
    // sin γ = 2·area/(|CA|·|CB|) at C; sin δ = 2·area/(|DA|·|DC|) at D.
    let sin_c = (abc.sqrt() / (2.0 * top(1) * top(2))).min(1.0);
    let sin_d = (acd.sqrt() / (2.0 * top(0) * w)).min(1.0);
    let c = two_circles(rac, rbc, sin_c);
    // D is on circle(A, AD) and circle(C, w): u3·Ḋ = ȧd, u4·Ḋ = u4·Ċ.
    let d_direct = two_circles(rad, c, sin_d);
    // Ċ - Ḋ is perpendicular to CD, and its component along DA is u3·Ċ - ȧd.
    let relative = (c + rad) / sin_d;
    let d = d_direct.min(c + relative);
    let grow = 1.0 + ROUNDING;
    Ok(Speeds {
        origin: ((c + d) / 2.0).min(c + relative / 2.0) * grow,
        angle: relative / w * grow,
        corners: c.max(d) * grow,
    })
}

/// The profile of the switch from lengths `la` to `lb`.
pub(crate) fn profile(w: f64, la: [f64; 3], lb: [f64; 3]) -> Result<Profile> {
    let leaves = (0..PIECES)
        .map(|k| {
            let (s0, s1) = (k as f64 / PIECES as f64, (k + 1) as f64 / PIECES as f64);
            Ok(Leaf { s0, s1, speeds: speeds(w, la, lb, s0, s1)?, tube: None })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Profile::new(leaves))
}
