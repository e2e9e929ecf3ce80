//! How fast a module can move during a switch: certified upper bounds on
//! its speeds, constant on each piece of [0, 1] (docs/algorithm.md §17.2),
//! and the motion over any sub-interval as their integral.

/// Upper bounds on how fast a module moves, per unit of s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Speeds {
    /// The end origin's speed.
    pub origin: f64,
    /// The end frame's angular speed (radians).
    pub angle: f64,
    /// The fastest corner's speed (in the module's base frame).
    pub corners: f64,
}

/// A bound on how far a module moves during a sub-interval of a switch:
/// between any two instants of it, its end origin moves at most `origin`,
/// its end frame turns by at most `angle` radians and each corner moves at
/// most `corners`, all in the module's base frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// How far the end origin can move.
    pub origin: f64,
    /// How far the end frame can turn (radians).
    pub angle: f64,
    /// How far any corner can move.
    pub corners: f64,
}

/// The box of leg angles `centre ± radius` (each angle) within which a
/// 3-RPS module's assembly is unique on a piece (docs/algorithm.md §17.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tube {
    pub centre: [f64; 3],
    pub radius: f64,
}

impl Tube {
    /// Whether `theta` lies in the box.
    pub(crate) fn holds(&self, theta: &[f64; 3]) -> bool {
        (0..3).all(|i| (theta[i] - self.centre[i]).abs() <= self.radius)
    }
}

/// One piece `[s0, s1]` of a switch and the speeds that bound it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Leaf {
    pub s0: f64,
    pub s1: f64,
    pub speeds: Speeds,
    /// For a 3-RPS module, the box that holds its assembly on the piece.
    pub tube: Option<Tube>,
}

/// The speeds of a switch `a → b` (`a < b`; the other direction is the
/// same path read backwards), piece by piece, in order, covering [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Profile {
    leaves: Vec<Leaf>,
}

impl Profile {
    /// A profile from its pieces (in order, covering [0, 1]).
    pub(crate) fn new(leaves: Vec<Leaf>) -> Self {
        Profile { leaves }
    }

    /// No motion at all (a switch to the same state).
    pub(crate) fn still() -> Self {
        Profile::new(vec![Leaf { s0: 0.0, s1: 1.0, speeds: Speeds::default(), tube: None }])
    }

    /// The motion over `[t0, t1]` (`t0 <= t1`): the integral of the speeds.
    pub(crate) fn motion(&self, t0: f64, t1: f64) -> Motion {
        let first = self.leaves.partition_point(|l| l.s1 <= t0);
        let mut m = Motion::default();
        for leaf in self.leaves[first..].iter().take_while(|l| l.s0 < t1) {
            let overlap = (leaf.s1.min(t1) - leaf.s0.max(t0)).max(0.0);
            m.origin += leaf.speeds.origin * overlap;
            m.angle += leaf.speeds.angle * overlap;
            m.corners += leaf.speeds.corners * overlap;
        }
        m
    }

    /// The largest motion from `s` to either end of `[t0, t1]`: how far the
    /// module can be from where it is at `s`, anywhere in the piece.
    pub(crate) fn reach_from(&self, s: f64, t0: f64, t1: f64) -> Motion {
        let (before, after) = (self.motion(t0, s), self.motion(s, t1));
        Motion {
            origin: before.origin.max(after.origin),
            angle: before.angle.max(after.angle),
            corners: before.corners.max(after.corners),
        }
    }

    /// A piece holding `s`.
    pub(crate) fn leaf_at(&self, s: f64) -> Option<&Leaf> {
        let i = self.leaves.partition_point(|l| l.s1 < s);
        self.leaves.get(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_integrates_the_pieces() {
        let speeds = |v: f64| Speeds { origin: v, angle: 2.0 * v, corners: 3.0 * v };
        let p = Profile::new(vec![
            Leaf { s0: 0.0, s1: 0.5, speeds: speeds(1.0), tube: None },
            Leaf { s0: 0.5, s1: 1.0, speeds: speeds(3.0), tube: None },
        ]);
        let m = p.motion(0.25, 0.75);
        assert_eq!(m, Motion { origin: 1.0, angle: 2.0, corners: 3.0 });
        assert_eq!(p.motion(0.0, 1.0).origin, 2.0);
        assert_eq!(p.motion(0.5, 0.5).origin, 0.0);
        let r = p.reach_from(0.5, 0.25, 0.75);
        assert_eq!(r.origin, 0.75);
        assert_eq!(p.leaf_at(0.5).unwrap().s1, 0.5);
        assert_eq!(p.leaf_at(0.6).unwrap().s0, 0.5);
        assert_eq!(p.leaf_at(1.0).unwrap().s1, 1.0);
    }
}
