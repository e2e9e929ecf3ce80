//! Warnings about a problem that the solvers would otherwise answer without
//! a hint: obstacles known only inside a case space smaller than the reach,
//! a target out of reach, a base module that collides whatever it does.

use crate::frame::Frame;
use crate::manipulator::Manipulator;
use crate::obstacle::Obstacles;

/// What is suspicious about a problem, one sentence each (empty when
/// nothing is). Costs one collision check per configuration of module 0.
pub fn advice<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    obstacles: Option<&O>,
) -> Vec<String> {
    let mut out = Vec::new();
    let reach = m.reach();
    let distance = target.b.norm();
    if distance > reach * (1.0 + 1e-9) {
        out.push(format!(
            "the target is {distance:.4} from the base, beyond the manipulator's reach ({reach:.4}): \
             no configuration comes closer than {:.4}",
            distance - reach
        ));
    }
    let Some(obstacles) = obstacles else { return out };
    if let Some(h) = obstacles.extent() {
        if h < reach * (1.0 - 1e-9) {
            out.push(format!(
                "the obstacles' case space [-h, h] (h = {h:.4}) does not contain the manipulator's reach \
                 (its reach bound is {reach:.4}): everything outside it counts as free"
            ));
        }
    }
    let first = &m.modules()[0];
    if (0..first.n_configs()).all(|j| obstacles.collides(&Frame::identity(), first, j)) {
        out.push(
            "module 0 collides in every configuration (an obstacle at the base): no configuration is collision-free"
                .to_string(),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ObstacleGrid;
    use crate::module::Module;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    #[test]
    fn each_warning_when_and_only_when_due() {
        let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 8).unwrap();
        let near = m.forward(&[3; 8]);
        let fine = ObstacleGrid::<2>::s_field(80, m.l_max()).unwrap();
        assert!(advice(&m, &near, Some(&fine)).is_empty());
        let small = ObstacleGrid::<2>::empty(32, m.l_max() / 3.0).unwrap();
        assert_eq!(advice(&m, &near, Some(&small)).len(), 1);
        let far = Frame { b: near.b * 10.0, ..near };
        assert!(advice(&m, &far, None::<&ObstacleGrid<2>>)[0].contains("beyond"));
        let full = ObstacleGrid::<2>::new(vec![true; 32 * 32], 32, m.l_max()).unwrap();
        assert!(advice(&m, &near, Some(&full))[0].contains("module 0"));
    }
}
