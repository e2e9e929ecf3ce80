//! The online algorithm [3.2], Fig. 3: inverse kinematics, then the loop of
//! finding the first collision, escaping and reconfiguration (SPEC 6).

use std::time::Instant;

use crate::error::{invalid, Result};
use crate::frame::Frame;
use crate::grid::ObstacleGrid;
use crate::ik::Search;
use crate::manipulator::{Manipulator, MeanMode};
use crate::rng::SplitMix64;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Suthakorn,
    TwoByTwo,
    Iteration,
    Paper,
}

impl Method {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "suthakorn" => Ok(Method::Suthakorn),
            "two-by-two" => Ok(Method::TwoByTwo),
            "iteration" => Ok(Method::Iteration),
            "paper" => Ok(Method::Paper),
            _ => Err(invalid!(
                "unknown method {name:?}: expected \"suthakorn\", \"two-by-two\", \"iteration\" or \"paper\""
            )),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub method: Method,
    /// N_itr: iterations of the iteration method and of each reconfiguration.
    pub iterations: usize,
    /// W of escaping's E = D + W·COL.
    pub weight: f64,
    pub seed: u64,
    pub mean: MeanMode,
    pub max_loops: usize,
    /// L of the distance D.
    pub l: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::Paper,
            iterations: 10,
            weight: 0.5,
            seed: 0,
            mean: MeanMode::ModuleMeans,
            max_loops: 1000,
            l: 0.1,
        }
    }
}

impl Options {
    pub fn check(&self) -> Result<()> {
        if !(self.weight.is_finite() && self.weight >= 0.0) {
            return Err(invalid!("weight must be a finite number >= 0, got {}", self.weight));
        }
        if self.max_loops < 1 {
            return Err(invalid!("max_loops must be at least 1, got {}", self.max_loops));
        }
        if !(self.l.is_finite() && self.l >= 0.0) {
            return Err(invalid!("L must be a finite number >= 0, got {}", self.l));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    NoEscape,
    LoopLimit,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NoEscape => "no-escape",
            Status::LoopLimit => "loop-limit",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    InverseKinematics,
    FirstCollision,
    Escaping,
    Reconfiguration,
}

impl StepKind {
    pub fn name(self) -> &'static str {
        match self {
            StepKind::InverseKinematics => "inverse-kinematics",
            StepKind::FirstCollision => "first-collision",
            StepKind::Escaping => "escaping",
            StepKind::Reconfiguration => "reconfiguration",
        }
    }
}

/// One row of Table 1: a step and the configuration after it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Step {
    pub kind: StepKind,
    pub m_col: Option<usize>,
    pub m_pos: Option<usize>,
    pub config: Vec<usize>,
}

/// An answer; `G` is how the end frame is held (a [`Frame`] in the core, a
/// flat matrix in the dimension-erased API).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution<G> {
    pub config: Vec<usize>,
    pub end_frame: G,
    /// D from the end frame to the target, lengths normalised [2.4].
    pub error: f64,
    pub collision_free: bool,
    pub status: Status,
    /// Passes of "finding the first collision", the first included.
    pub loops: usize,
    pub online_seconds: f64,
    pub trace: Vec<Step>,
}

impl<G> Solution<G> {
    pub fn map_end_frame<H>(self, f: impl FnOnce(G) -> H) -> Solution<H> {
        Solution {
            config: self.config,
            end_frame: f(self.end_frame),
            error: self.error,
            collision_free: self.collision_free,
            status: self.status,
            loops: self.loops,
            online_seconds: self.online_seconds,
            trace: self.trace,
        }
    }
}

/// Solves one problem: a configuration whose end frame is near `target`
/// and, for [`Method::Paper`], whose module areas avoid the obstacles.
pub fn solve<const D: usize>(
    m: &Manipulator<D>,
    target: &Frame<D>,
    obstacles: Option<&ObstacleGrid<D>>,
    opts: &Options,
) -> Result<Solution<Frame<D>>> {
    opts.check()?;
    let start = Instant::now();
    let mut rng = SplitMix64::new(opts.seed);
    let mut search = Search::new(m, *target, m.metric(opts.l), opts.mean);
    let mut trace = Vec::new();
    let mut record = |kind, m_col, m_pos, config: &[usize]| {
        trace.push(Step { kind, m_col, m_pos, config: config.to_vec() })
    };
    match opts.method {
        Method::Suthakorn => search.suthakorn()?,
        Method::TwoByTwo | Method::Paper => search.two_by_two(&mut rng)?,
        Method::Iteration => {
            search.two_by_two(&mut rng)?;
            search.iterate(&mut rng, 0, opts.iterations)?;
        }
    }
    record(StepKind::InverseKinematics, None, None, &search.config());

    let (mut status, mut loops) = (Status::Ok, 0);
    if opts.method == Method::Paper {
        let mut previous: Option<(usize, usize)> = None; // (m_col, m_pos) of the last escaping
        loop {
            loops += 1;
            let config = search.config();
            let m_col = obstacles.and_then(|g| g.first_collision(m, &config));
            record(StepKind::FirstCollision, m_col, None, &config);
            let Some(m_col) = m_col else { break };
            if loops == opts.max_loops {
                status = Status::LoopLimit;
                break;
            }
            // [D.7]: the same first collision again steps the posterior module back.
            let m_pos = match previous {
                Some((c, p)) if c == m_col => p.checked_sub(1),
                _ => m_col.checked_sub(1),
            };
            let Some(m_pos) = m_pos else {
                status = Status::NoEscape;
                break;
            };
            let grid = obstacles.expect("a collision implies a grid");
            search.escape(grid, m_col, m_pos, opts.weight);
            record(StepKind::Escaping, Some(m_col), Some(m_pos), &search.config());
            search.iterate(&mut rng, m_col + 1, opts.iterations)?;
            record(StepKind::Reconfiguration, Some(m_col), None, &search.config());
            previous = Some((m_col, m_pos));
        }
    }

    let config = search.config();
    let end_frame = m.forward(&config);
    let collision_free = obstacles.is_none_or(|g| g.first_collision(m, &config).is_none());
    Ok(Solution {
        error: m.metric(opts.l).distance(&end_frame, target),
        config,
        end_frame,
        collision_free,
        status,
        loops,
        online_seconds: start.elapsed().as_secs_f64(),
        trace,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::module::Module;
    use crate::targets::real_targets;

    const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

    fn vgt(n: usize) -> Manipulator<2> {
        Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), n).unwrap()
    }

    #[test]
    fn ok_answers_are_collision_free_and_traced() {
        let m = vgt(20);
        let grid = ObstacleGrid::<2>::s_field(80, 1.5).unwrap();
        for (target, config) in real_targets(&m, Some(&grid), 20, 3).unwrap() {
            assert_eq!(grid.first_collision(&m, &config), None, "real targets are collision-free");
            let s = solve(&m, &target, Some(&grid), &Options::default()).unwrap();
            assert_eq!(s.collision_free, s.status == Status::Ok);
            assert_eq!(s.trace[0].kind, StepKind::InverseKinematics);
            let passes = s.trace.iter().filter(|t| t.kind == StepKind::FirstCollision).count();
            assert_eq!(passes, s.loops);
            assert!((s.error - m.metric(0.1).distance(&m.forward(&s.config), &target)).abs() < 1e-15);
            // The same seed gives the same answer.
            assert_eq!(solve(&m, &target, Some(&grid), &Options::default()).unwrap().config, s.config);
        }
    }

    #[test]
    fn iterations_reduce_the_two_by_two_error() {
        let m = vgt(20);
        let mean_error = |method| {
            let targets = real_targets(&m, None, 30, 9).unwrap();
            let opts = Options { method, ..Options::default() };
            targets.iter().map(|(t, _)| solve(&m, t, None, &opts).unwrap().error).sum::<f64>() / 30.0
        };
        let (su, tw, it) = (mean_error(Method::Suthakorn), mean_error(Method::TwoByTwo), mean_error(Method::Iteration));
        assert!(it < tw && tw < su, "suthakorn {su}, two-by-two {tw}, iteration {it}");
    }

    #[test]
    fn without_obstacles_one_pass_suffices() {
        let m = vgt(7);
        let (target, _) = real_targets(&m, None, 1, 1).unwrap().remove(0);
        let s = solve(&m, &target, None, &Options::default()).unwrap();
        assert_eq!((s.status, s.loops, s.collision_free), (Status::Ok, 1, true));
        let single = vgt(1);
        let (target, config) = real_targets(&single, None, 1, 2).unwrap().remove(0);
        assert_eq!(solve(&single, &target, None, &Options::default()).unwrap().config, config);
    }

    #[test]
    fn bad_options_are_errors() {
        let m = vgt(3);
        let t = m.forward(&[0, 0, 0]);
        for opts in [
            Options { max_loops: 0, ..Options::default() },
            Options { weight: f64::NAN, ..Options::default() },
            Options { l: -1.0, ..Options::default() },
        ] {
            assert!(solve(&m, &t, None, &opts).is_err());
        }
    }
}
