//! The spatial 3-RPS module [4.1.2], Fig. 8, as docs/algorithm.md §2 fixes it.

use std::f64::consts::PI;

use nalgebra::Matrix3;

use crate::error::{Error, Result};
use crate::frame::{Frame, Vector, MAX_LENGTH};
use crate::module::{actuator_states, is_module_length, Build, Module, MIN_MODULE_LENGTH};

type P = Vector<3>;

pub(crate) const PAIRS: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

pub(crate) fn radial(i: usize) -> P {
    let phi = 2.0 * PI * i as f64 / 3.0;
    P::new(phi.cos(), phi.sin(), 0.0)
}

/// Leg i rotates in the vertical plane through the z axis and A_i.
fn moving_corner(a: f64, l: f64, theta: f64, i: usize) -> P {
    radial(i) * (a + l * theta.cos()) + P::z() * (l * theta.sin())
}

/// Solves the plate's closure `|B_i - B_k| = √3·b` for the leg angles.
pub(crate) fn leg_angles(a: f64, b: f64, l: [f64; 3]) -> Result<[f64; 3]> {
    let corners = |t: &[f64; 3]| [0, 1, 2].map(|i| moving_corner(a, l[i], t[i], i));
    let residuals = |bs: &[P; 3]| PAIRS.map(|(i, k)| (bs[i] - bs[k]).norm_squared() - 3.0 * b * b);
    let mut theta = [PI / 2.0; 3];
    for _ in 0..50 {
        let bs = corners(&theta);
        let f = residuals(&bs);
        let db = [0, 1, 2].map(|i| (-radial(i) * theta[i].sin() + P::z() * theta[i].cos()) * l[i]);
        let mut jac = Matrix3::zeros();
        for (row, &(i, k)) in PAIRS.iter().enumerate() {
            let diff = bs[i] - bs[k];
            jac[(row, i)] = 2.0 * diff.dot(&db[i]);
            jac[(row, k)] = -2.0 * diff.dot(&db[k]);
        }
        let step = jac
            .lu()
            .solve(&-P::from(f))
            .ok_or_else(|| Error::Geometry(format!("3-RPS: singular Newton step for legs {l:?}")))?;
        for i in 0..3 {
            theta[i] += step[i];
        }
        if step.amax() <= 1e-15 {
            break;
        }
    }
    let f = residuals(&corners(&theta));
    let worst = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(worst <= 1e-12 * b * b) || theta.iter().any(|t| t.sin() <= 0.0) {
        return Err(Error::Geometry(format!(
            "3-RPS: the plate cannot be assembled above the base for legs {l:?} (a = {a:?}, b = {b:?})"
        )));
    }
    Ok(theta)
}

/// The end frame and corners A1..A3, B1..B3 of one 3-RPS configuration.
fn assemble(a: f64, b: f64, l: [f64; 3]) -> Result<(Frame<3>, Vec<P>)> {
    Ok(place(a, l, leg_angles(a, b, l)?))
}

/// The end frame and corners of the module whose legs have lengths `l` and
/// angles `theta`.
pub(crate) fn place(a: f64, l: [f64; 3], theta: [f64; 3]) -> (Frame<3>, Vec<P>) {
    let bs = [0, 1, 2].map(|i| moving_corner(a, l[i], theta[i], i));
    let centroid = (bs[0] + bs[1] + bs[2]) / 3.0;
    let z = (bs[1] - bs[0]).cross(&(bs[2] - bs[0])).normalize();
    let x = (bs[0] - centroid).normalize();
    let y = z.cross(&x);
    let r = Matrix3::from_columns(&[x, y, z]);
    let mut corners: Vec<P> = (0..3).map(|i| radial(i) * a).collect();
    corners.extend(bs);
    (Frame { r, b: centroid }, corners)
}

impl Module<3> {
    /// A 3-RPS module: base circumradius `a`, plate circumradius `b`, the
    /// discrete states of legs 1, 2, 3.
    pub fn rps(a: f64, b: f64, legs: [&[f64]; 3]) -> Result<Self> {
        for (name, v) in [("a", a), ("b", b)] {
            if !is_module_length(v) {
                return Err(Error::Invalid(format!(
                    "3-RPS {name} must be a length from {MIN_MODULE_LENGTH:e} to {MAX_LENGTH:e}, got {v:?}"
                )));
            }
        }
        let actuators = [
            actuator_states("leg 1", legs[0])?,
            actuator_states("leg 2", legs[1])?,
            actuator_states("leg 3", legs[2])?,
        ];
        let build = Build::Rps { a, b, states: actuators.clone() };
        Module::from_actuators(&actuators, build, |l| assemble(a, b, l))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_legs_translate() {
        let s = [1.0 / 20.0, 1.5 / 20.0];
        let m = Module::rps(1.0 / 20.0, 1.0 / 20.0, [&s, &s, &s]).unwrap();
        assert_eq!(m.n_configs(), 8);
        for (j, l) in [(0, s[0]), (7, s[1])] {
            let g = m.frame(j);
            assert!((g.b - P::new(0.0, 0.0, l)).norm() < 1e-14, "{:?}", g.b);
            assert!((g.r - Matrix3::identity()).abs().max() < 1e-14);
        }
        // Unequal legs tilt the plate but keep it rigid.
        let g = m.frame(1);
        assert!((g.r.transpose() * g.r - Matrix3::identity()).abs().max() < 1e-12);
        assert!(g.r[(2, 2)] < 1.0 - 1e-6);
    }

    #[test]
    fn plate_that_cannot_close_is_an_error() {
        let l = [0.01];
        assert!(Module::rps(1.0, 0.01, [&l, &l, &l]).is_err());
    }
}
