//! Frames of SE(2)/SE(3) [App. A], the distance D, and the projection onto
//! SO(d) [App. B]. One type for both dimensions: `D` is 2 or 3.

use nalgebra::{Matrix2, Matrix3, SMatrix, SVector};

use crate::error::{invalid, Result};

/// A D×D matrix: a rotation block, or a general matrix in the mean-frame estimate.
pub type Rot<const D: usize> = SMatrix<f64, D, D>;
/// A point or translation of D coordinates.
pub type Vector<const D: usize> = SVector<f64, D>;

/// The largest coordinate or length dahm accepts anywhere: frames'
/// translations, module corners, shapes, case spaces. Products of two stay
/// far from overflow (a distance of 1e154 would square to infinity), which
/// parry's predicates and the grid's cell arithmetic need.
pub const MAX_LENGTH: f64 = 1e9;

/// The smallest case space half size dahm accepts, and the unit below which
/// no grid cell may shrink: cells stay normal floating-point numbers whose
/// boundaries keep their relative precision (the grid's conservative test).
pub const MIN_LENGTH: f64 = 1e-9;

/// The largest normalised length (a length divided by L_min) dahm works
/// with: its square, and sums of such squares, stay finite, so no distance
/// overflows to infinity.
pub const MAX_NORMALISED: f64 = 1e150;

/// Up to this deviation from orthonormal (`max |RᵀR - I|`) a given frame is
/// used exactly as given: rotations computed in floating point or typed to
/// seven digits (docs/algorithm.md §1.1).
pub const RIGID_TOLERANCE: f64 = 1e-6;

/// Up to this deviation a given frame is accepted and projected onto the
/// nearest rigid transform (its rotation block replaced by its polar
/// factor): hand-typed frames such as cos 30° written 0.866 (deviation about
/// 5e-5). Beyond it a frame is refused as scaled or sheared.
pub const NEAR_RIGID_TOLERANCE: f64 = 1e-3;

/// A homogeneous transform `[[r, b], [0, 1]]`. `r` is a rotation for every
/// real frame; the unprojected mean of the workspace-mean estimate (docs/algorithm.md §3)
/// uses the same type with a general matrix `r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame<const D: usize> {
    /// The rotation block R.
    pub r: Rot<D>,
    /// The translation b.
    pub b: Vector<D>,
}

impl<const D: usize> Frame<D> {
    /// The identity frame (the manipulator's base).
    pub fn identity() -> Self {
        Frame { r: Rot::<D>::identity(), b: Vector::<D>::zeros() }
    }

    /// `self ∘ other`, the matrix product of the homogeneous forms.
    #[inline]
    pub fn compose(&self, other: &Self) -> Self {
        Frame { r: self.r * other.r, b: self.r * other.b + self.b }
    }

    /// A point given in this frame, expressed in the frame's parent.
    #[inline]
    pub fn apply(&self, p: &Vector<D>) -> Vector<D> {
        self.r * p + self.b
    }

    /// The same frame with its rotation block replaced by `polar(r)`.
    pub fn projected(&self) -> Result<Self> {
        Ok(Frame { r: polar(&self.r)?, b: self.b })
    }

    /// Row-major `(D+1)×(D+1)` homogeneous matrix.
    pub fn to_homogeneous(&self) -> Vec<f64> {
        let n = D + 1;
        let mut out = vec![0.0; n * n];
        for i in 0..D {
            for j in 0..D {
                out[i * n + j] = self.r[(i, j)];
            }
            out[i * n + D] = self.b[i];
        }
        out[n * n - 1] = 1.0;
        out
    }

    /// Reads a row-major homogeneous matrix and checks that it is a rigid
    /// transform: finite, last row `[0 … 0 1]`, `r` orthonormal with det +1
    /// to [`RIGID_TOLERANCE`] (used as given), or to
    /// [`NEAR_RIGID_TOLERANCE`] (projected onto the nearest rotation).
    pub fn from_homogeneous(m: &[f64], what: &str) -> Result<Self> {
        let n = D + 1;
        if m.len() != n * n {
            return Err(invalid!("{what} must be a {n}x{n} matrix for a {D}D manipulator"));
        }
        if m.iter().any(|v| !v.is_finite()) {
            return Err(invalid!("{what} has non-finite entries"));
        }
        let last_row_ok = (0..n).all(|j| m[D * n + j] == if j == D { 1.0 } else { 0.0 });
        if !last_row_ok {
            return Err(invalid!("{what} must have last row [0, ..., 0, 1]"));
        }
        let r = Rot::<D>::from_fn(|i, j| m[i * n + j]);
        let b = Vector::<D>::from_fn(|i, _| m[i * n + D]);
        if b.iter().any(|v| !(v.abs() <= MAX_LENGTH)) {
            return Err(invalid!("{what} has a translation beyond {MAX_LENGTH:e} in magnitude"));
        }
        let off = (r.transpose() * r - Rot::<D>::identity()).abs().max();
        if !(off <= NEAR_RIGID_TOLERANCE) || determinant(&r) <= 0.0 {
            return Err(invalid!(
                "{what} is not a rigid transform: its rotation block must be orthonormal with determinant +1 \
                 (measured max |RᵀR - I| = {off:.3e}, accepted up to {NEAR_RIGID_TOLERANCE:.0e}; det = {:.6})",
                determinant(&r)
            ));
        }
        if off <= RIGID_TOLERANCE {
            Ok(Frame { r, b })
        } else {
            Ok(Frame { r: polar(&r)?, b })
        }
    }
}

/// The rotation angle θ ∈ [0, π] of `r` (docs/algorithm.md §1), well conditioned near 0.
#[inline]
pub fn rotation_angle<const D: usize>(r: &Rot<D>) -> f64 {
    if D == 2 {
        r[(1, 0)].atan2(r[(0, 0)]).abs()
    } else {
        let s = ((r[(2, 1)] - r[(1, 2)]).powi(2) + (r[(0, 2)] - r[(2, 0)]).powi(2) + (r[(1, 0)] - r[(0, 1)]).powi(2))
            .sqrt();
        s.atan2(r[(0, 0)] + r[(1, 1)] + r[(2, 2)] - 1.0)
    }
}

/// The determinant of a 2×2 or 3×3 matrix.
pub fn determinant<const D: usize>(m: &Rot<D>) -> f64 {
    if D == 2 {
        m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)]
    } else {
        m[(0, 0)] * (m[(1, 1)] * m[(2, 2)] - m[(1, 2)] * m[(2, 1)])
            - m[(0, 1)] * (m[(1, 0)] * m[(2, 2)] - m[(1, 2)] * m[(2, 0)])
            + m[(0, 2)] * (m[(1, 0)] * m[(2, 1)] - m[(1, 1)] * m[(2, 0)])
    }
}

/// The distance D of [App. A]: `sqrt(|b1-b2|²·s² + L²θ²)`, where `s` divides
/// lengths by L_min to normalise them [2.4] (`s = 1` for the plain D).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metric {
    /// L, the length that weights the angle.
    pub l: f64,
    /// The factor applied to translations (1 / L_min for the normalised D).
    pub scale: f64,
}

impl Metric {
    /// The distance D of [App. A] without normalisation.
    pub fn plain(l: f64) -> Self {
        Metric { l, scale: 1.0 }
    }

    /// D between two frames: `sqrt(|b1-b2|²·s² + L²θ²)`, θ the rotation angle of R1ᵀR2.
    #[inline]
    pub fn distance<const D: usize>(&self, g1: &Frame<D>, g2: &Frame<D>) -> f64 {
        let t = self.position_squared(&g1.b, &g2.b);
        let theta = rotation_angle(&(g1.r.transpose() * g2.r));
        let d = (t + self.l * self.l * theta * theta).sqrt();
        if d.is_finite() {
            d
        } else {
            // Squares beyond the range of f64 (lengths the checks refuse
            // before any solve): the same D, scaled so that it does not
            // overflow.
            let position = (g1.b - g2.b).iter().fold(0.0f64, |a, v| a.hypot(*v));
            (position * self.scale).hypot(self.l * theta)
        }
    }

    /// The position part of D, `|b1-b2|·s`: never above D of frames at
    /// `b1` and `b2`, whatever their rotations (also after rounding).
    #[inline]
    pub fn position_part<const D: usize>(&self, b1: &Vector<D>, b2: &Vector<D>) -> f64 {
        self.position_squared(b1, b2).sqrt()
    }

    #[inline]
    fn position_squared<const D: usize>(&self, b1: &Vector<D>, b2: &Vector<D>) -> f64 {
        (b1 - b2).norm_squared() * self.scale * self.scale
    }
}

/// Projection onto SO(d) [B.3]: `U diag(1, …, s) Vᵀ` with `s = sign det(U Vᵀ)`
/// applied to the column of U of the smallest singular value. When the two
/// smallest singular values are both below 1e-12 the nearest rotation is not
/// unique (e.g. the mean of 0° and 180°); the one this SVD gives is taken —
/// deterministic, and the identity for the zero matrix (docs/algorithm.md §1.3).
pub fn polar<const D: usize>(m: &Rot<D>) -> Result<Rot<D>> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(invalid!("polar: the matrix has non-finite entries"));
    }
    // nalgebra's SVD is generic only over dimension types with extra bounds;
    // the two sizes we need are routed through their fixed-size types.
    let (u, s, vt): (Rot<D>, Vector<D>, Rot<D>) = if D == 2 {
        let svd = Matrix2::from_fn(|i, j| m[(i, j)]).svd(true, true);
        let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
        (
            Rot::from_fn(|i, j| u[(i, j)]),
            Vector::from_fn(|i, _| svd.singular_values[i]),
            Rot::from_fn(|i, j| vt[(i, j)]),
        )
    } else {
        let svd = Matrix3::from_fn(|i, j| m[(i, j)]).svd(true, true);
        let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
        (
            Rot::from_fn(|i, j| u[(i, j)]),
            Vector::from_fn(|i, _| svd.singular_values[i]),
            Rot::from_fn(|i, j| vt[(i, j)]),
        )
    };
    let mut u = u;
    if determinant(&(u * vt)) < 0.0 {
        // Of tied smallest singular values, the last column (as NumPy, whose
        // singular values come in descending order).
        let k = (0..D).rev().min_by(|&a, &b| s[a].total_cmp(&s[b])).expect("D > 0");
        for i in 0..D {
            u[(i, k)] = -u[(i, k)];
        }
    }
    Ok(u * vt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn rot2(a: f64) -> Rot<2> {
        Rot::<2>::new(a.cos(), -a.sin(), a.sin(), a.cos())
    }

    fn rot3(axis: [f64; 3], a: f64) -> Rot<3> {
        let v = nalgebra::Vector3::from(axis);
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(v), a);
        *r.matrix()
    }

    fn frame3(axis: [f64; 3], a: f64, b: [f64; 3]) -> Frame<3> {
        Frame { r: rot3(axis, a), b: Vector::<3>::from(b) }
    }

    #[test]
    fn angle_2d_and_3d() {
        assert!((rotation_angle(&rot2(0.3)) - 0.3).abs() < 1e-15);
        assert!((rotation_angle(&rot2(-2.0)) - 2.0).abs() < 1e-15);
        assert!((rotation_angle(&rot3([1.0, 2.0, 3.0], 1.1)) - 1.1).abs() < 1e-14);
        assert!((rotation_angle(&rot3([0.0, 0.0, 1.0], 1e-9)) - 1e-9).abs() < 1e-20);
    }

    #[test]
    fn polar_of_a_scaled_reflection_is_a_rotation() {
        let m = Rot::<3>::new(2.0, 0.1, 0.0, 0.0, 1.0, 0.2, 0.0, 0.0, -0.5);
        let r = polar(&m).unwrap();
        assert!((r.transpose() * r - Rot::<3>::identity()).abs().max() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        // Not unique: a deterministic rotation, the identity for zero.
        assert_eq!(polar(&Rot::<2>::zeros()).unwrap(), Rot::<2>::identity());
        let half_turns = (rot2(0.0) + rot2(std::f64::consts::PI)) / 2.0;
        let r = polar(&half_turns).unwrap();
        assert!((r.transpose() * r - Rot::<2>::identity()).abs().max() < 1e-12);
        assert_eq!(polar(&half_turns).unwrap(), r);
    }

    #[test]
    fn svd_orders_singular_values_descending() {
        // The tie rule of `polar` relies on it.
        let m = Rot::<3>::new(1.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 2.0);
        let s = Matrix3::from_fn(|i, j| m[(i, j)]).svd(false, false).singular_values;
        assert!(s[0] >= s[1] && s[1] >= s[2], "{s:?}");
    }

    #[test]
    fn homogeneous_round_trip_and_rejection() {
        let g = frame3([1.0, 0.0, 1.0], 0.7, [0.1, 0.2, 0.3]);
        let h = g.to_homogeneous();
        assert_eq!(Frame::<3>::from_homogeneous(&h, "g").unwrap(), g);
        let mut bad = h.clone();
        bad[0] *= 2.0;
        assert!(Frame::<3>::from_homogeneous(&bad, "g").is_err());
        // Hand-typed: accepted and projected onto the nearest rotation.
        let typed = [0.866, -0.5, 0.1, 0.5, 0.866, 0.2, 0.0, 0.0, 1.0];
        let g = Frame::<2>::from_homogeneous(&typed, "g").unwrap();
        assert!((g.r.transpose() * g.r - Rot::<2>::identity()).abs().max() < 1e-12);
        assert!((rotation_angle(&g.r) - std::f64::consts::FRAC_PI_6).abs() < 1e-4);
        // Rigid to 1e-6: used exactly as given.
        let close = [0.8660254, -0.5, 0.1, 0.5, 0.8660254, 0.2, 0.0, 0.0, 1.0];
        assert_eq!(Frame::<2>::from_homogeneous(&close, "g").unwrap().to_homogeneous(), close.to_vec());
        assert!(Frame::<2>::from_homogeneous(&h, "g").is_err());
    }

    proptest! {
        #[test]
        fn distance_is_a_metric(
            a1 in prop::array::uniform3(-1.0f64..1.0), t1 in -3.0f64..3.0, b1 in prop::array::uniform3(-2.0f64..2.0),
            a2 in prop::array::uniform3(-1.0f64..1.0), t2 in -3.0f64..3.0, b2 in prop::array::uniform3(-2.0f64..2.0),
            a3 in prop::array::uniform3(-1.0f64..1.0), t3 in -3.0f64..3.0, b3 in prop::array::uniform3(-2.0f64..2.0),
        ) {
            prop_assume!([a1, a2, a3].iter().all(|a| a.iter().map(|x| x * x).sum::<f64>() > 1e-3));
            let (g1, g2, g3) = (frame3(a1, t1, b1), frame3(a2, t2, b2), frame3(a3, t3, b3));
            let d = Metric::plain(0.1);
            prop_assert!(d.distance(&g1, &g1) < 1e-7);
            prop_assert!((d.distance(&g1, &g2) - d.distance(&g2, &g1)).abs() < 1e-12);
            prop_assert!(d.distance(&g1, &g3) <= d.distance(&g1, &g2) + d.distance(&g2, &g3) + 1e-12);
            // Left invariance: D(h g1, h g2) = D(g1, g2).
            let hd = d.distance(&g3.compose(&g1), &g3.compose(&g2));
            prop_assert!((hd - d.distance(&g1, &g2)).abs() < 1e-9);
        }

        #[test]
        fn polar_returns_a_rotation(m in prop::array::uniform9(-1.0f64..1.0)) {
            let m = Rot::<3>::from_row_slice(&m);
            prop_assume!(m.svd(false, false).singular_values.min() > 1e-6);
            let r = polar(&m).unwrap();
            prop_assert!((r.transpose() * r - Rot::<3>::identity()).abs().max() < 1e-12);
            prop_assert!((r.determinant() - 1.0).abs() < 1e-12);
        }

        #[test]
        fn polar_of_a_rotation_is_itself(axis in prop::array::uniform3(-1.0f64..1.0), a in -3.0f64..3.0) {
            prop_assume!(axis.iter().map(|x| x * x).sum::<f64>() > 1e-3);
            let r = rot3(axis, a);
            prop_assert!((polar(&r).unwrap() - r).abs().max() < 1e-12);
            let r2 = rot2(a);
            prop_assert!((polar(&r2).unwrap() - r2).abs().max() < 1e-12);
        }
    }
}
