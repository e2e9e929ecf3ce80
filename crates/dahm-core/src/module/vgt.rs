//! The planar VGT module [1], [4.1.1], as docs/algorithm.md §2 fixes it.

use crate::error::{Error, Result};
use crate::frame::{Frame, Rot, Vector, MAX_LENGTH};
use crate::module::{actuator_states, is_module_length, Build, Module, MIN_MODULE_LENGTH};

type P = Vector<2>;

/// The intersection of circle(p0, r0) and circle(p1, r1) on the left of p0→p1.
fn left_intersection(p0: P, r0: f64, p1: P, r1: f64, what: &str) -> Result<P> {
    let d = (p1 - p0).norm();
    let a = (r0 * r0 - r1 * r1 + d * d) / (2.0 * d);
    let h2 = r0 * r0 - a * a;
    if !(d > 0.0 && h2 > 0.0) {
        return Err(Error::Geometry(format!(
            "VGT: the lengths cannot close triangle {what} (sides {d:?}, {r0:?}, {r1:?})"
        )));
    }
    let ex = (p1 - p0) / d;
    let left = P::new(-ex.y, ex.x);
    Ok(p0 + ex * a + left * h2.sqrt())
}

/// The end frame and corners A, B, C, D of one VGT configuration.
pub(crate) fn assemble(w: f64, ad: f64, ac: f64, bc: f64) -> Result<(Frame<2>, Vec<P>)> {
    let a = P::new(-w / 2.0, 0.0);
    let b = P::new(w / 2.0, 0.0);
    let c = left_intersection(a, ac, b, bc, "ABC")?;
    let d = left_intersection(a, ad, c, w, "ACD")?;
    let x = (c - d).normalize();
    let r = Rot::<2>::new(x.x, -x.y, x.y, x.x);
    Ok((Frame { r, b: (c + d) / 2.0 }, vec![a, b, c, d]))
}

impl Module<2> {
    /// A VGT module: fixed links AB, CD of length `link`; actuators AD, AC,
    /// BC with the given discrete states.
    pub fn vgt(link: f64, ad: &[f64], ac: &[f64], bc: &[f64]) -> Result<Self> {
        if !is_module_length(link) {
            return Err(Error::Invalid(format!(
                "VGT link must be a length from {MIN_MODULE_LENGTH:e} to {MAX_LENGTH:e}, got {link:?}"
            )));
        }
        let actuators = [actuator_states("ad", ad)?, actuator_states("ac", ac)?, actuator_states("bc", bc)?];
        let build = Build::Vgt { link, states: actuators.clone() };
        Module::from_actuators(&actuators, build, |[ad, ac, bc]| assemble(link, ad, ac, bc))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Module<2> {
        let s = [1.0 / 20.0, 1.5 / 20.0];
        Module::vgt(1.0 / 20.0, &s, &s, &s).unwrap()
    }

    #[test]
    fn spec_check_values() {
        let m = paper();
        let w = 1.0 / 20.0;
        assert_eq!(m.n_configs(), 8);
        let g0 = m.frame(0);
        assert!((g0.b - P::new(-w / 2.0, w * 3f64.sqrt() / 2.0)).norm() < 1e-15);
        assert!((g0.r - Rot::<2>::identity()).abs().max() < 1e-15);
        let g7 = m.frame(7);
        assert!((g7.b - P::new(-w / 2.0, 2f64.sqrt() * w)).norm() < 1e-15);
        assert!((g7.r - Rot::<2>::identity()).abs().max() < 1e-15);
    }

    #[test]
    fn impossible_triangle_is_an_error() {
        let w = 1.0 / 20.0;
        assert!(Module::vgt(w, &[w], &[0.1 * w], &[3.0 * w]).is_err());
        assert!(Module::vgt(-w, &[w], &[w], &[w]).is_err());
    }
}
