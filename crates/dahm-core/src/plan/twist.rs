//! The constant-twist path of SE(2)/SE(3) that a table module follows
//! during a switch (docs/algorithm.md §17.1): `g(s) = g_a ∘ exp(s·ξ)` with
//! `ξ = log(g_a⁻¹ ∘ g_b)`, the body twist (v, ω) that is constant along it.
//! Rotations by π (two shortest ways round) and the identity (no axis) are
//! handled explicitly so that the path is always defined and deterministic.

use std::f64::consts::PI;

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use crate::frame::{rotation_angle, Frame, Rot, Vector};

/// A body twist: the end origin moves at `|v|` and the frame turns at
/// `angle` radians per unit of s, constantly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Twist<const D: usize> {
    /// The rotation vector (2D: only its z component is used).
    w: Vector3<f64>,
    /// The linear velocity in the moving frame.
    v: Vector<D>,
}

impl<const D: usize> Twist<D> {
    /// How fast the end origin moves, per unit of s.
    pub(crate) fn speed(&self) -> f64 {
        self.v.norm()
    }
    /// How fast the frame turns (radians per unit of s), at most π.
    pub(crate) fn turn(&self) -> f64 {
        self.w.norm()
    }
}

/// Below this angle the series of the exp/log coefficients are used (their
/// closed forms cancel); their first omitted terms are below 1e-21 here.
const SMALL: f64 = 1e-3;

/// sin(x)/x, (1 - cos x)/x², (x - sin x)/x³.
fn coefficients(x: f64) -> (f64, f64, f64) {
    let x2 = x * x;
    if x < SMALL {
        let x4 = x2 * x2;
        (1.0 - x2 / 6.0 + x4 / 120.0, 0.5 - x2 / 24.0 + x4 / 720.0, 1.0 / 6.0 - x2 / 120.0 + x4 / 5040.0)
    } else {
        let half = (0.5 * x).sin();
        (x.sin() / x, 2.0 * half * half / x2, (x - x.sin()) / (x2 * x))
    }
}

/// (1/x²)(1 - x sin x / (2(1 - cos x))) = (1 - (x/2) cot(x/2)) / x², the
/// W² coefficient of the inverse of SE(3)'s V.
fn inverse_coefficient(x: f64) -> f64 {
    let x2 = x * x;
    if x < SMALL {
        1.0 / 12.0 + x2 / 720.0 + x2 * x2 / 30240.0
    } else {
        let y = 0.5 * x;
        (1.0 - y * y.cos() / y.sin()) / x2
    }
}

fn hat(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)])
}

/// The rotation vector of `r` (angle in [0, π]). At π the axis is the
/// symmetric part's, its sign the one that makes its largest component
/// positive (the two ways round are equally short).
fn log_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let angle = rotation_angle(r);
    let skew = vee(r); // 2 sin(angle) · axis
    if angle < SMALL {
        let a2 = angle * angle;
        return skew * (0.5 * (1.0 + a2 / 6.0 + 7.0 * a2 * a2 / 360.0));
    }
    if angle.sin() > 1e-3 {
        return skew * (angle / (2.0 * angle.sin()));
    }
    // Near π: (R + Rᵀ)/2 - cos(angle)·I = (1 - cos(angle))·n nᵀ.
    let c = angle.cos();
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * c;
    let k = (0..3).max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)])).unwrap_or(0);
    let mut axis: Vector3<f64> = b.column(k).into_owned() / (b[(k, k)].max(0.0) * (1.0 - c)).sqrt();
    axis /= axis.norm();
    let toward = axis.dot(&skew);
    if toward < 0.0 || (toward.abs() <= 1e-12 && axis[axis.iamax()] < 0.0) {
        axis = -axis;
    }
    axis * angle
}

/// The twist whose exponential is `g` (`g` rigid).
pub(crate) fn log<const D: usize>(g: &Frame<D>) -> Twist<D> {
    if D == 2 {
        let mut angle = g.r[(1, 0)].atan2(g.r[(0, 0)]);
        if angle <= -PI {
            angle = PI; // a half turn goes the positive way round
        }
        let (a, bc, _) = coefficients(angle.abs());
        let b = bc * angle; // (1 - cos θ)/θ with its sign
        let t = Vector2::new(g.b[0], g.b[1]);
        // V = [[a, -b], [b, a]]; its inverse is its transpose over a² + b².
        let v = Matrix2::new(a, b, -b, a) * t / (a * a + b * b);
        return Twist { w: Vector3::new(0.0, 0.0, angle), v: Vector::<D>::from_fn(|i, _| v[i]) };
    }
    let r = Matrix3::from_fn(|i, j| g.r[(i, j)]);
    let w = log_rotation(&r);
    let x = w.norm();
    let wh = hat(&w);
    let v_inv = Matrix3::identity() - wh * 0.5 + wh * wh * inverse_coefficient(x);
    let v = v_inv * Vector3::new(g.b[0], g.b[1], g.b[2]);
    Twist { w, v: Vector::<D>::from_fn(|i, _| v[i]) }
}

/// `exp(s·ξ)`.
pub(crate) fn exp<const D: usize>(xi: &Twist<D>, s: f64) -> Frame<D> {
    let w = xi.w * s;
    if D == 2 {
        let angle = w.z;
        let (a, bc, _) = coefficients(angle.abs());
        let b = bc * angle;
        let t = Matrix2::new(a, -b, b, a) * Vector2::new(xi.v[0] * s, xi.v[1] * s);
        let (sin, cos) = angle.sin_cos();
        let r = Rot::<D>::from_fn(|i, j| [[cos, -sin], [sin, cos]][i][j]);
        return Frame { r, b: Vector::<D>::from_fn(|i, _| t[i]) };
    }
    let x = w.norm();
    let (a, b, c) = coefficients(x);
    let wh = hat(&w);
    let w2 = wh * wh;
    let r = Matrix3::identity() + wh * a + w2 * b;
    let v = Matrix3::identity() + wh * b + w2 * c;
    let t = v * Vector3::new(xi.v[0] * s, xi.v[1] * s, xi.v[2] * s);
    Frame { r: Rot::<D>::from_fn(|i, j| r[(i, j)]), b: Vector::<D>::from_fn(|i, _| t[i]) }
}

/// The inverse of a rigid frame.
pub(crate) fn inverse<const D: usize>(g: &Frame<D>) -> Frame<D> {
    let rt = g.r.transpose();
    Frame { r: rt, b: -(rt * g.b) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    fn uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn rot3(w: Vector3<f64>) -> Rot<3> {
        *nalgebra::Rotation3::from_scaled_axis(w).matrix()
    }

    fn close<const D: usize>(g: &Frame<D>, h: &Frame<D>, tol: f64) -> bool {
        (g.r - h.r).abs().max() < tol && (g.b - h.b).abs().max() < tol
    }

    #[test]
    fn exp_inverts_log_in_both_dimensions() {
        let mut rng = SplitMix64::new(3);
        for _ in 0..500 {
            let q = uniform(&mut rng, -PI, PI);
            let g2 = Frame::<2> {
                r: Rot::<2>::new(q.cos(), -q.sin(), q.sin(), q.cos()),
                b: Vector::<2>::new(uniform(&mut rng, -1.0, 1.0), uniform(&mut rng, -1.0, 1.0)),
            };
            assert!(close(&exp(&log(&g2), 1.0), &g2, 1e-12));
            let w =
                Vector3::new(uniform(&mut rng, -1.0, 1.0), uniform(&mut rng, -1.0, 1.0), uniform(&mut rng, -1.0, 1.0));
            let w = w * (uniform(&mut rng, 0.0, PI) / w.norm());
            let g3 = Frame::<3> { r: rot3(w), b: Vector::<3>::new(0.3, -0.2, 0.5) };
            assert!(close(&exp(&log(&g3), 1.0), &g3, 1e-10), "{w:?}");
        }
    }

    #[test]
    fn the_identity_a_half_turn_and_tiny_turns() {
        let id3 = Frame::<3> { r: Rot::<3>::identity(), b: Vector::<3>::new(1.0, 2.0, 3.0) };
        let xi = log(&id3);
        assert_eq!(xi.turn(), 0.0);
        assert!((xi.speed() - 14f64.sqrt()).abs() < 1e-15);
        // A half turn: either way is as short; the path is a half turn at every s.
        for axis in [Vector3::x(), Vector3::y(), Vector3::z(), Vector3::new(1.0, -2.0, 0.5).normalize()] {
            let g = Frame::<3> { r: rot3(axis * PI), b: Vector::<3>::new(0.1, 0.0, 0.0) };
            let xi = log(&g);
            assert!((xi.turn() - PI).abs() < 1e-12);
            assert!(close(&exp(&xi, 1.0), &g, 1e-12), "{axis:?}");
            let half = exp(&xi, 0.5);
            assert!((rotation_angle(&half.r) - PI / 2.0).abs() < 1e-12);
        }
        let g2 = Frame::<2> { r: Rot::<2>::new(-1.0, -0.0, -0.0, -1.0), b: Vector::<2>::new(0.0, 1.0) };
        let xi = log(&g2);
        assert_eq!(xi.w.z, PI);
        assert!(close(&exp(&xi, 1.0), &g2, 1e-15));
        for x in [1e-9, 1e-5, 2e-4] {
            let g = Frame::<3> { r: rot3(Vector3::new(x, 0.0, 0.0)), b: Vector::<3>::new(0.0, 1.0, 0.0) };
            assert!(close(&exp(&log(&g), 1.0), &g, 1e-15));
            assert!((log(&g).turn() - x).abs() < 1e-15 * x.max(1.0));
        }
    }

    #[test]
    fn speeds_are_constant_along_the_path() {
        let g = Frame::<3> { r: rot3(Vector3::new(0.3, -1.1, 0.4)), b: Vector::<3>::new(0.2, 0.1, -0.4) };
        let xi = log(&g);
        let n = 1000;
        for k in 0..n {
            let (s0, s1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            let (g0, g1) = (exp(&xi, s0), exp(&xi, s1));
            let step = (g1.b - g0.b).norm() * n as f64;
            assert!((step - xi.speed()).abs() < 1e-5 * xi.speed(), "{step} vs {}", xi.speed());
            let turn = rotation_angle(&(g0.r.transpose() * g1.r)) * n as f64;
            assert!((turn - xi.turn()).abs() < 1e-8, "{turn} vs {}", xi.turn());
        }
    }
}
