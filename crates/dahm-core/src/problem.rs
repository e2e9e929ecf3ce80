//! What a solve is asked and what it answers: the methods, the options and
//! their check, the statuses, the steps of the trace, a method's outcome and
//! the measured solution (docs/algorithm.md §6.9, §6.10).

use crate::error::{invalid, Result};
use crate::manipulator::MeanMode;

/// Checks L, the length weighting the angle in D: a length from 0 to
/// [`MAX_LENGTH`](crate::frame::MAX_LENGTH), so that L·π, and any distance
/// weighted by it, stays finite. A solve, `evaluate` and `distance` share it.
pub fn check_l(l: f64) -> Result<()> {
    if !(0.0..=crate::frame::MAX_LENGTH).contains(&l) {
        return Err(invalid!("`l` must be a length from 0 to {:e}, got {l:?}", crate::frame::MAX_LENGTH));
    }
    Ok(())
}

/// A solution method. Its name is what `dahm.solve(method=...)` takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The Suthakorn method: modules chosen one by one from the base.
    Suthakorn,
    /// The two-by-two searching method [3.2 A].
    TwoByTwo,
    /// Two-by-two, then random pair iterations [D.3–D.5].
    Iteration,
    /// The paper's obstacle avoidance: two-by-two, then the loop of first
    /// collision, escaping and reconfiguration [3.2].
    Paper,
    /// The paper's loop with `k` pending modules per search (k = 2: Paper).
    MultiModule,
    /// The exact optimum by branch and bound (docs/algorithm.md §12).
    Exhaustive,
    /// The paper's answer (or a steered growth) improved by collision-aware
    /// local moves within a budget of evaluations (docs/algorithm.md §11).
    Refine,
}

impl Method {
    /// Every method of the core, in the order the documentation lists them.
    pub const ALL: [Method; 7] = [
        Method::Suthakorn,
        Method::TwoByTwo,
        Method::Iteration,
        Method::Paper,
        Method::MultiModule,
        Method::Refine,
        Method::Exhaustive,
    ];

    /// The name `dahm.solve` and the CLI use.
    pub fn name(self) -> &'static str {
        match self {
            Method::Suthakorn => "suthakorn",
            Method::TwoByTwo => "two-by-two",
            Method::Iteration => "iteration",
            Method::Paper => "paper",
            Method::MultiModule => "multi-module",
            Method::Refine => "refine",
            Method::Exhaustive => "exhaustive",
        }
    }

    /// Whether the method only solves inverse kinematics (obstacles are
    /// reported, not avoided).
    pub fn ik_only(self) -> bool {
        matches!(self, Method::Suthakorn | Method::TwoByTwo | Method::Iteration)
    }

    /// Whether the method avoids the chain's collision with itself unless
    /// told otherwise: the methods beyond the paper do; the paper's method
    /// and inverse kinematics keep the paper's setting (they do not), so that
    /// their answers stay the paper's configuration for configuration.
    pub fn avoids_itself_by_default(self) -> bool {
        !(self.ik_only() || self == Method::Paper)
    }

    /// The options the method reads, by the names of [`Options`]'s fields,
    /// beyond [`Options::READ_BY_ALL`]; it ignores the others (a test checks
    /// that changing one leaves its answer as it was). The Python layer keeps
    /// the same list (python/dahm/options.py, compared by a test) to warn of
    /// an option given to a method that ignores it.
    pub fn options(self) -> &'static [&'static str] {
        match self {
            Method::Suthakorn => &["l", "mean"],
            Method::TwoByTwo => &["l", "mean", "seed"],
            Method::Iteration => &["l", "mean", "seed", "iterations"],
            Method::Paper => &["l", "mean", "seed", "iterations", "weight", "max_loops"],
            Method::MultiModule => &["l", "mean", "seed", "iterations", "weight", "max_loops", "k"],
            Method::Refine => {
                &["l", "mean", "seed", "iterations", "weight", "max_loops", "budget", "restarts", "threads"]
            }
            Method::Exhaustive => &["l"],
        }
    }

    /// The method of a name.
    pub fn parse(name: &str) -> Result<Self> {
        Method::ALL.into_iter().find(|m| m.name() == name).ok_or_else(|| {
            let names: Vec<String> = Method::ALL.iter().map(|m| format!("{:?}", m.name())).collect();
            invalid!("unknown method {name:?}: expected one of {}", names.join(", "))
        })
    }
}

/// What a solve is asked to do; [`Options::default`] is the paper's setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The method that solves the problem.
    pub method: Method,
    /// N_itr: iterations of the iteration method and of each reconfiguration.
    pub iterations: usize,
    /// W of escaping's E = D + W·COL.
    pub weight: f64,
    /// The seed of the method's random draws (one SplitMix64 for the whole solve, docs/algorithm.md §5).
    pub seed: u64,
    /// How undecided modules are estimated (docs/algorithm.md §3.5).
    pub mean: MeanMode,
    /// The most passes of the loop before [`Status::LoopLimit`].
    pub max_loops: usize,
    /// L of the distance D.
    pub l: f64,
    /// Pending modules per search of [`Method::MultiModule`] (2 ≤ k ≤ N).
    pub k: usize,
    /// Whether the solution keeps its trace of steps.
    pub trace: bool,
    /// `(position, angle)`: an answer is `reached` when it is collision-free
    /// and within both (length units, radians).
    pub tol: Option<(f64, f64)>,
    /// Evaluations [`Method::Refine`] may spend at most (None: its default,
    /// [`crate::DEFAULT_BUDGET`]); docs/algorithm.md §11.
    pub budget: Option<u64>,
    /// Paper starts of [`Method::Refine`] (None: its default,
    /// [`crate::DEFAULT_RESTARTS`]).
    pub restarts: Option<usize>,
    /// Whether a module that meets another module of the chain collides
    /// (docs/algorithm.md §16); None: the method's default
    /// ([`Method::avoids_itself_by_default`]).
    pub self_collision: Option<bool>,
    /// Worker threads on which [`Method::Refine`] runs the independent parts
    /// of one solve (its starts, and the searches of each round;
    /// docs/algorithm.md §11.5): 1 runs them in turn on the calling thread,
    /// 0 uses one per core. The answer is the same for any count; other
    /// methods ignore it. Default 1.
    pub threads: usize,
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
            k: 3,
            trace: true,
            tol: None,
            budget: None,
            restarts: None,
            self_collision: None,
            threads: 1,
        }
    }
}

impl Options {
    /// The options every method reads: the method, the tolerance and the
    /// self-collision setting decide how any answer is measured, and a
    /// solution keeps the steps its method has (none for refine and
    /// exhaustive, so `trace = false` asks nothing of them they do not do).
    pub const READ_BY_ALL: [&'static str; 4] = ["method", "tol", "self_collision", "trace"];

    /// Whether the solve avoids the chain's collision with itself.
    pub fn avoids_itself(&self) -> bool {
        self.self_collision.unwrap_or_else(|| self.method.avoids_itself_by_default())
    }

    /// Checks the options against a manipulator of `n_modules` modules.
    /// Its messages, and [`check_values`](Self::check_values)' and
    /// `check_l`'s, mark the option they name in backquotes (`` `k` ``),
    /// as the warnings do, so that a caller can name it in its own words.
    pub fn check(&self, n_modules: usize) -> Result<()> {
        self.check_values()?;
        if self.method == Method::MultiModule && n_modules < 2 {
            // No k would do: say so, not "k must be in 2..=1".
            return Err(invalid!(
                "method multi-module moves 2 or more modules at a time and needs at least 2 modules, got {n_modules}"
            ));
        }
        if self.method == Method::MultiModule && !(2..=n_modules).contains(&self.k) {
            // The default k = 3 fails on a 2-module chain: say that it is the default and what it needs.
            let default = Options::default().k;
            let why = if self.k == default {
                format!(" (multi-module's default k = {default} needs at least {default} modules)")
            } else {
                String::new()
            };
            return Err(invalid!("`k` must be in 2..={n_modules} (the number of modules), got {}{why}", self.k));
        }
        Ok(())
    }

    /// Checks the values that need no manipulator (all but `k`'s range).
    pub fn check_values(&self) -> Result<()> {
        if !(self.weight.is_finite() && self.weight >= 0.0) {
            return Err(invalid!("`weight` must be a finite number >= 0, got {:?}", self.weight));
        }
        if self.max_loops < 1 {
            return Err(invalid!("`max_loops` must be at least 1, got {}", self.max_loops));
        }
        check_l(self.l)?;
        if let Some((p, a)) = self.tol {
            if !(p.is_finite() && p >= 0.0 && a.is_finite() && a >= 0.0) {
                return Err(invalid!("`tol` must be two finite numbers >= 0 (position, angle), got ({p:?}, {a:?})"));
            }
        }
        if self.restarts == Some(0) {
            return Err(invalid!("`restarts` must be at least 1, got 0"));
        }
        if self.budget == Some(0) {
            return Err(invalid!("`budget` must be at least 1 evaluation, got 0"));
        }
        Ok(())
    }
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The answer is collision-free (or there are no obstacles).
    Ok,
    /// The paper's loop: the posterior module stepped back past the base.
    NoEscape,
    /// The paper's loop ran `max_loops` passes.
    LoopLimit,
    /// The method ended on an answer that collides (inverse kinematics only,
    /// which does not avoid obstacles; the GA's best; refine when it found
    /// no collision-free configuration within its budget).
    Collides,
    /// The exhaustive method proved that no configuration is collision-free.
    Infeasible,
}

impl Status {
    /// Every status, in the order of their codes (a batch's `statuses`).
    pub const ALL: [Status; 5] =
        [Status::Ok, Status::NoEscape, Status::LoopLimit, Status::Collides, Status::Infeasible];

    /// The status's index in [`Status::ALL`].
    pub fn code(self) -> u8 {
        Status::ALL.iter().position(|&s| s == self).unwrap_or(0) as u8
    }

    /// The name `dahm.solve` and the batch columns use.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NoEscape => "no-escape",
            Status::LoopLimit => "loop-limit",
            Status::Collides => "collides",
            Status::Infeasible => "infeasible",
        }
    }
}

/// The kind of a step of the paper's loop (the rows of Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    /// Step 1: every module decided by inverse kinematics.
    InverseKinematics,
    /// Step 2: the first module from the base that collides was looked for.
    FirstCollision,
    /// Step 3: the posterior module re-chosen so that the first collision ends.
    Escaping,
    /// Step 4: the anterior part re-chosen by iterations.
    Reconfiguration,
}

impl StepKind {
    /// Every kind of step, in the order of their codes.
    pub const ALL: [StepKind; 4] =
        [StepKind::InverseKinematics, StepKind::FirstCollision, StepKind::Escaping, StepKind::Reconfiguration];

    /// The kind's index in [`StepKind::ALL`].
    pub fn code(self) -> u8 {
        StepKind::ALL.iter().position(|&k| k == self).unwrap_or(0) as u8
    }

    /// The name a trace step carries (`TraceStep.step` in Python).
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
    /// What the step did.
    pub kind: StepKind,
    /// The first collision module, where the step has one.
    pub m_col: Option<usize>,
    /// The posterior module of an escaping step.
    pub m_pos: Option<usize>,
    /// The configuration after the step.
    pub config: Vec<usize>,
}

/// The steps of a solve, kept only when asked for.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    keep: bool,
    steps: Vec<Step>,
}

impl Trace {
    /// A trace that records steps only when `keep` is true.
    pub fn new(keep: bool) -> Self {
        Trace { keep, steps: Vec::new() }
    }
    /// Records one step (nothing unless the trace keeps steps).
    pub fn record(&mut self, kind: StepKind, m_col: Option<usize>, m_pos: Option<usize>, config: &[usize]) {
        if self.keep {
            self.steps.push(Step { kind, m_col, m_pos, config: config.to_vec() });
        }
    }
    /// The recorded steps, in order.
    pub fn into_steps(self) -> Vec<Step> {
        self.steps
    }
}

/// What a method found, before the answer is measured.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The configuration found.
    pub config: Vec<usize>,
    /// How the method ended (before the answer is checked against the obstacles).
    pub status: Status,
    /// Passes of "finding the first collision", the first included.
    pub loops: usize,
    /// Candidate end frames (or configurations) the method evaluated.
    pub evaluations: u64,
    /// The steps, when kept.
    pub trace: Trace,
    /// What the method itself has to say about its answer (added to the
    /// answer's warnings).
    pub warnings: Vec<String>,
}

/// An answer; `G` is how the end frame is held (a [`crate::Frame`] in the core, a
/// flat matrix in the dimension-erased API).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution<G> {
    /// One configuration index per module, 0-based.
    pub config: Vec<usize>,
    /// The end frame of the configuration.
    pub end_frame: G,
    /// The target the method steered to: the given one, or its projection
    /// onto the nearest rigid transform when it was only near-rigid.
    pub target: G,
    /// D from the end frame to the target, lengths normalised [2.4].
    pub error: f64,
    /// Distance between the end and target origins, in length units.
    pub position_error: f64,
    /// Rotation angle between the end and target frames, in radians.
    pub angle_error: f64,
    /// Whether no module collides with the obstacles (true without obstacles).
    pub collision_free: bool,
    /// Whether no two modules of the answer meet (docs/algorithm.md §16),
    /// reported whatever the option.
    pub self_collision_free: bool,
    /// With a tolerance: collision-free and within it; None without one.
    pub reached: Option<bool>,
    /// How the solve ended; [`Status::Ok`] only for a collision-free answer.
    pub status: Status,
    /// Passes of "finding the first collision", the first included.
    pub loops: usize,
    /// Candidate end frames (or configurations) the method evaluated.
    pub evaluations: u64,
    /// The time the solve took, in seconds.
    pub online_seconds: f64,
    /// The steps of the paper's loop, when kept (empty otherwise).
    pub trace: Vec<Step>,
    /// What is suspicious about the problem (docs/algorithm.md §15.3). An
    /// option a sentence names is in backquotes (`` `budget` ``), its name
    /// in [`Options`], so a caller can show its own name for it.
    pub warnings: Vec<String>,
}

impl<G> Solution<G> {
    /// The same solution with its frames held another way.
    pub fn map_frames<H>(self, f: impl Fn(G) -> H) -> Solution<H> {
        Solution {
            config: self.config,
            end_frame: f(self.end_frame),
            target: f(self.target),
            error: self.error,
            position_error: self.position_error,
            angle_error: self.angle_error,
            collision_free: self.collision_free,
            self_collision_free: self.self_collision_free,
            reached: self.reached,
            status: self.status,
            loops: self.loops,
            evaluations: self.evaluations,
            online_seconds: self.online_seconds,
            trace: self.trace,
            warnings: self.warnings,
        }
    }
}
