//! The API with the dimension as a run-time value, for callers such as the
//! Python bindings: flat row-major arrays in and out, every input checked.

use std::sync::Arc;

use crate::error::{invalid, reserve, Result};
use crate::frame::{Frame, Vector};
use crate::goal::GoalOrigin;
use crate::grid::ObstacleGrid;
use crate::manipulator::Manipulator;
use crate::module::{Build, Module};
use crate::obstacle::{Avoid, Contact, Obstacles};
use crate::plan::Sweeper;
use crate::planning::{self, Plan, PlanOptions};
use crate::problem::{check_l, Options, Solution};
use crate::solve::{answer, solve};
use crate::targets;
use crate::workspace::{workspace, Workspace, WorkspaceOptions};

/// A module of either dimension, shared (modules are immutable).
#[derive(Debug, Clone)]
pub enum AnyModule {
    /// In two dimensions.
    D2(Arc<Module<2>>),
    /// In three dimensions.
    D3(Arc<Module<3>>),
}

/// A manipulator of either dimension.
#[derive(Debug, Clone)]
pub enum AnyManipulator {
    /// In two dimensions.
    D2(Manipulator<2>),
    /// In three dimensions.
    D3(Manipulator<3>),
}

/// An obstacle grid of either dimension.
#[derive(Debug, Clone)]
pub enum AnyGrid {
    /// In two dimensions.
    D2(ObstacleGrid<2>),
    /// In three dimensions.
    D3(ObstacleGrid<3>),
}

/// A solution with its end frame as a flat `(d+1)×(d+1)` matrix.
pub type AnySolution = Solution<Vec<f64>>;

macro_rules! each_dim {
    ($value:expr, $enum:ident, |$x:ident| $body:expr) => {
        match $value {
            $enum::D2($x) => $body,
            $enum::D3($x) => $body,
        }
    };
}

/// Obstacles of either dimension, as the solvers see them (a grid, or a
/// scene of shapes in one of its collision modes).
#[derive(Clone, Copy)]
pub enum AnyObstacles<'a> {
    /// In two dimensions.
    D2(&'a dyn Obstacles<2>),
    /// In three dimensions.
    D3(&'a dyn Obstacles<3>),
}

impl AnyObstacles<'_> {
    /// 2 or 3.
    pub fn dim(&self) -> usize {
        match self {
            AnyObstacles::D2(_) => 2,
            AnyObstacles::D3(_) => 3,
        }
    }
}

/// Runs a function generic over D on a manipulator and optional obstacles of
/// the same dimension.
macro_rules! with_obstacles {
    ($m:expr, $obstacles:expr, |$mm:ident, $oo:ident| $body:expr) => {
        match ($m, $obstacles) {
            (AnyManipulator::D2($mm), None) => {
                let $oo: Option<&dyn Obstacles<2>> = None;
                $body
            }
            (AnyManipulator::D3($mm), None) => {
                let $oo: Option<&dyn Obstacles<3>> = None;
                $body
            }
            (AnyManipulator::D2($mm), Some(AnyObstacles::D2(o))) => {
                let $oo = Some(o);
                $body
            }
            (AnyManipulator::D3($mm), Some(AnyObstacles::D3(o))) => {
                let $oo = Some(o);
                $body
            }
            (m, Some(o)) => Err(invalid!("obstacles are {}D but the manipulator is {}D", o.dim(), m.dim())),
        }
    };
}

/// Runs `$body` with the manipulator, its sweeper and the obstacles of one
/// dimension (`$oo` an `Option<&dyn Obstacles<D>>`).
macro_rules! with_sweeper {
    ($m:expr, $sweeper:expr, $obstacles:expr, |$mm:ident, $ss:ident, $oo:ident| $body:expr) => {
        match ($m, $sweeper, $obstacles) {
            (AnyManipulator::D2($mm), AnySweeper::D2($ss), None) => {
                let $oo: Option<&dyn Obstacles<2>> = None;
                $body
            }
            (AnyManipulator::D2($mm), AnySweeper::D2($ss), Some(AnyObstacles::D2(o))) => {
                let $oo = Some(o);
                $body
            }
            (AnyManipulator::D3($mm), AnySweeper::D3($ss), None) => {
                let $oo: Option<&dyn Obstacles<3>> = None;
                $body
            }
            (AnyManipulator::D3($mm), AnySweeper::D3($ss), Some(AnyObstacles::D3(o))) => {
                let $oo = Some(o);
                $body
            }
            (m, _, Some(o)) if o.dim() != m.dim() => {
                Err(invalid!("obstacles are {}D but the manipulator is {}D", o.dim(), m.dim()))
            }
            _ => Err(invalid!("the sweeper belongs to a manipulator of another dimension")),
        }
    };
}

fn flatten<const D: usize>(frames: impl IntoIterator<Item = Frame<D>>) -> Vec<f64> {
    frames.into_iter().flat_map(|g| g.to_homogeneous()).collect()
}

/// Points as one flat list.
fn flat_points<const D: usize>(points: &[Vector<D>]) -> Vec<f64> {
    points.iter().flat_map(|p| p.iter().copied()).collect()
}

fn points<const D: usize>(flat: &[f64], what: &str) -> Result<Vec<Vector<D>>> {
    if !flat.len().is_multiple_of(D) {
        return Err(invalid!("{what} must have {D} coordinates per point"));
    }
    Ok(flat.chunks_exact(D).map(Vector::<D>::from_column_slice).collect())
}

fn table<const D: usize>(frames: &[f64], corners: &[Vec<f64>]) -> Result<Module<D>> {
    let n = (D + 1) * (D + 1);
    if !frames.len().is_multiple_of(n) {
        return Err(invalid!("frames must be an array of {}x{} matrices", D + 1, D + 1));
    }
    let frames = frames
        .chunks_exact(n)
        .enumerate()
        .map(|(j, f)| Frame::<D>::from_homogeneous(f, &format!("frames[{j}]")))
        .collect::<Result<Vec<_>>>()?;
    let corners = corners
        .iter()
        .enumerate()
        .map(|(j, c)| points::<D>(c, &format!("corners[{j}]")))
        .collect::<Result<Vec<_>>>()?;
    Module::from_table(frames, corners)
}

fn check_dim(dim: usize) -> Result<()> {
    if dim == 2 || dim == 3 {
        Ok(())
    } else {
        Err(invalid!("dim must be 2 or 3, got {dim}"))
    }
}

impl AnyModule {
    /// A VGT module ([`Module::vgt`]).
    pub fn vgt(link: f64, ad: &[f64], ac: &[f64], bc: &[f64]) -> Result<Self> {
        Ok(AnyModule::D2(Arc::new(Module::vgt(link, ad, ac, bc)?)))
    }

    /// A 3-RPS module ([`Module::rps`]).
    pub fn rps(a: f64, b: f64, legs: [&[f64]; 3]) -> Result<Self> {
        Ok(AnyModule::D3(Arc::new(Module::rps(a, b, legs)?)))
    }

    /// `frames`: J flat `(dim+1)²` matrices; `corners`: one flat point list
    /// per configuration.
    pub fn from_table(dim: usize, frames: &[f64], corners: &[Vec<f64>]) -> Result<Self> {
        check_dim(dim)?;
        Ok(match dim {
            2 => AnyModule::D2(Arc::new(table::<2>(frames, corners)?)),
            _ => AnyModule::D3(Arc::new(table::<3>(frames, corners)?)),
        })
    }

    /// 2 or 3.
    pub fn dim(&self) -> usize {
        each_dim!(self, AnyModule, |m| m.dim())
    }
    /// The number of configurations.
    pub fn n_configs(&self) -> usize {
        each_dim!(self, AnyModule, |m| m.n_configs())
    }
    /// The end frames, J flat `(d+1)²` matrices.
    pub fn frames(&self) -> Vec<f64> {
        each_dim!(self, AnyModule, |m| flatten(m.frames().iter().copied()))
    }
    /// The corner points of each configuration, flat.
    pub fn corners(&self) -> Vec<Vec<f64>> {
        each_dim!(self, AnyModule, |m| m.corners().iter().map(|c| flat_points(c)).collect())
    }
    /// The centres, J flat points.
    pub fn centers(&self) -> Vec<f64> {
        each_dim!(self, AnyModule, |m| m.centers().iter().flat_map(|p| p.iter().copied()).collect())
    }
    /// The radii, one per configuration.
    pub fn radii(&self) -> Vec<f64> {
        each_dim!(self, AnyModule, |m| m.radii().to_vec())
    }
    /// The module during the switch from configuration `a` to `b` at `s` in
    /// [0, 1] (docs/algorithm.md §17.1): its end frame (flat) and corners.
    pub fn transition(&self, a: usize, b: usize, s: f64) -> Result<(Vec<f64>, Vec<f64>)> {
        each_dim!(self, AnyModule, |m| {
            let (g, corners) = m.transition(a, b, s)?;
            Ok((g.to_homogeneous(), flat_points(&corners)))
        })
    }

    /// How the module was built (its actuators, or a table).
    pub fn build(&self) -> Build {
        each_dim!(self, AnyModule, |m| m.build().clone())
    }

    /// The module's mean frame, a flat matrix.
    pub fn mean_frame(&self) -> Vec<f64> {
        each_dim!(self, AnyModule, |m| m.mean_frame().to_homogeneous())
    }
}

fn config_of<const D: usize>(m: &Manipulator<D>, config: &[i64]) -> Result<Vec<usize>> {
    named_config(m, config, "config")
}

/// `config_of` for an argument of another name (its messages say `name`).
fn named_config<const D: usize>(m: &Manipulator<D>, config: &[i64], name: &str) -> Result<Vec<usize>> {
    let config = config
        .iter()
        .enumerate()
        .map(|(i, &j)| usize::try_from(j).map_err(|_| invalid!("{name}[{i}] = {j} is negative")))
        .collect::<Result<Vec<_>>>()?;
    m.check_named_config(&config, name)?;
    Ok(config)
}

fn solve_d<const D: usize>(
    m: &Manipulator<D>,
    obstacles: Option<&dyn Obstacles<D>>,
    target: &[f64],
    opts: &Options,
) -> Result<AnySolution> {
    let target = Frame::<D>::from_homogeneous(target, "target")?;
    Ok(solve(m, &target, obstacles, opts)?.map_frames(|g| g.to_homogeneous()))
}

impl AnyManipulator {
    /// A chain of modules, which must share one dimension.
    pub fn new(modules: &[AnyModule]) -> Result<Self> {
        let Some(first) = modules.first() else {
            return Err(invalid!("a manipulator needs at least one module"));
        };
        let dim = first.dim();
        if let Some(i) = modules.iter().position(|m| m.dim() != dim) {
            return Err(invalid!(
                "modules must share one dimension: module 0 is {dim}D, module {i} is {}D",
                modules[i].dim()
            ));
        }
        // Every module has the first one's dimension, so each pick succeeds.
        Ok(match first {
            AnyModule::D2(_) => AnyManipulator::D2(Manipulator::new(
                modules.iter().filter_map(|m| if let AnyModule::D2(m) = m { Some(m.clone()) } else { None }).collect(),
            )?),
            AnyModule::D3(_) => AnyManipulator::D3(Manipulator::new(
                modules.iter().filter_map(|m| if let AnyModule::D3(m) = m { Some(m.clone()) } else { None }).collect(),
            )?),
        })
    }

    /// 2 or 3.
    pub fn dim(&self) -> usize {
        match self {
            AnyManipulator::D2(_) => 2,
            AnyManipulator::D3(_) => 3,
        }
    }
    /// N, the number of modules.
    pub fn n_modules(&self) -> usize {
        each_dim!(self, AnyManipulator, |m| m.n_modules())
    }
    /// L_min ([`Manipulator::l_min`]).
    pub fn l_min(&self) -> f64 {
        each_dim!(self, AnyManipulator, |m| m.l_min())
    }
    /// L_max ([`Manipulator::l_max`]).
    pub fn l_max(&self) -> f64 {
        each_dim!(self, AnyManipulator, |m| m.l_max())
    }
    /// The reach bound ([`Manipulator::reach`]).
    pub fn reach(&self) -> f64 {
        each_dim!(self, AnyManipulator, |m| m.reach())
    }
    /// The extent bound ([`Manipulator::extent`]).
    pub fn extent(&self) -> f64 {
        each_dim!(self, AnyManipulator, |m| m.extent())
    }
    /// The least distance between two modules tested for self-collision.
    pub fn self_gap(&self) -> usize {
        each_dim!(self, AnyManipulator, |m| m.self_gap())
    }
    /// The same chain with another self-collision gap ([`Manipulator::with_self_gap`]).
    pub fn with_self_gap(&self, gap: usize) -> Result<Self> {
        Ok(match self {
            AnyManipulator::D2(m) => AnyManipulator::D2(m.clone().with_self_gap(gap)?),
            AnyManipulator::D3(m) => AnyManipulator::D3(m.clone().with_self_gap(gap)?),
        })
    }
    /// The modules, base first.
    pub fn modules(&self) -> Vec<AnyModule> {
        match self {
            AnyManipulator::D2(m) => m.modules().iter().cloned().map(AnyModule::D2).collect(),
            AnyManipulator::D3(m) => m.modules().iter().cloned().map(AnyModule::D3).collect(),
        }
    }
    /// The number of configurations of each module.
    pub fn module_configs(&self) -> Vec<usize> {
        each_dim!(self, AnyManipulator, |m| m.modules().iter().map(|x| x.n_configs()).collect())
    }

    /// The end frame of a configuration (checked), a flat matrix.
    pub fn forward(&self, config: &[i64]) -> Result<Vec<f64>> {
        each_dim!(self, AnyManipulator, |m| Ok(m.forward(&config_of(m, config)?).to_homogeneous()))
    }

    /// Checks flat `configs`, rows of one index per module, each as a
    /// configuration of this manipulator: row `r` is named `{name}[{r}]` in
    /// the message, so a list of configurations names the one out of range.
    pub fn check_configs(&self, configs: &[i64], name: &str) -> Result<()> {
        let n = self.n_modules();
        if !configs.len().is_multiple_of(n) {
            return Err(invalid!("{name} must have {n} indices per row"));
        }
        each_dim!(self, AnyManipulator, |m| {
            for (r, row) in configs.chunks(n).enumerate() {
                named_config(m, row, &format!("{name}[{r}]"))?;
            }
            Ok(())
        })
    }

    /// Checks a swept test's margin for this manipulator
    /// ([`crate::plan::check_margin`]), as a plan does before any test.
    pub fn check_margin(&self, margin: f64) -> Result<()> {
        crate::plan::check_margin(margin, self.reach())
    }

    /// Checks solver options for this manipulator, as a solve does before
    /// any work: [`Options::check`], and the exhaustive method's size limit.
    pub fn check_options(&self, opts: &Options) -> Result<()> {
        opts.check(self.n_modules())?;
        if opts.method == crate::Method::Exhaustive {
            // A long chain's refusal in one short sentence first, as a solve gives it.
            each_dim!(self, AnyManipulator, |m| crate::solve::check_exhaustive(m, opts))?;
            each_dim!(self, AnyManipulator, |m| crate::exhaustive::check_size(m))?;
        }
        Ok(())
    }

    /// The base frame and each module's end frame, N + 1 flat matrices.
    pub fn module_frames(&self, config: &[i64]) -> Result<Vec<f64>> {
        each_dim!(self, AnyManipulator, |m| Ok(flatten(m.module_frames(&config_of(m, config)?))))
    }

    /// Solves one problem ([`crate::solve()`]) for a flat target frame.
    pub fn solve(&self, target: &[f64], obstacles: Option<AnyObstacles<'_>>, opts: &Options) -> Result<AnySolution> {
        with_obstacles!(self, obstacles, |m, o| solve_d(m, o, target, opts))
    }

    /// `count` real targets: flat frames and configurations, one per row;
    /// with `itself`, configurations that also miss themselves.
    pub fn real_targets(
        &self,
        obstacles: Option<AnyObstacles<'_>>,
        itself: bool,
        count: usize,
        seed: u64,
    ) -> Result<(Vec<f64>, Vec<usize>)> {
        let (side, n) = (self.dim() + 1, self.n_modules());
        // Both outputs reserved before any draw: a count that does not fit
        // is an error, not an abort halfway.
        let what = || format!("count = {count} real targets");
        let mut frames = reserve(count.saturating_mul(side * side), &what)?;
        let mut configs = reserve(count.saturating_mul(n), &what)?;
        with_obstacles!(self, obstacles, |m, o| {
            targets::each_real_target(m, o, itself, count, seed, |frame, config| {
                frames.extend(frame.to_homogeneous());
                configs.extend(config);
            })
        })?;
        Ok((frames, configs))
    }

    /// For a batch of configurations (flat, one row of `n_modules` each): the
    /// normalised distance of each end frame to `target`, what it must avoid
    /// costs (the obstacles' penalty, C* for a grid, plus with `itself` one
    /// per pair of modules that meet; 0 without anything to avoid), and
    /// whether no two of its modules meet. The GA evaluates a population in
    /// one call.
    pub fn evaluate(
        &self,
        target: &[f64],
        obstacles: Option<AnyObstacles<'_>>,
        configs: &[i64],
        l: f64,
        itself: bool,
    ) -> Result<Evaluation> {
        check_l(l)?;
        let n = self.n_modules();
        if !configs.len().is_multiple_of(n) {
            return Err(invalid!("configs must have {n} indices per row"));
        }
        with_obstacles!(self, obstacles, |m, o| {
            let target = Frame::from_homogeneous(target, "target")?;
            let metric = m.metric(l);
            let avoid = Avoid::new(o, itself);
            let rows = configs.len() / n;
            let what = || format!("configs: a column of answers for {rows} configurations");
            let mut out = Evaluation {
                distances: crate::error::reserve(rows, &what)?,
                penalties: crate::error::reserve(rows, &what)?,
                self_collision_free: crate::error::reserve(rows, &what)?,
            };
            for (r, row) in configs.chunks_exact(n).enumerate() {
                crate::interrupt::check()?;
                // The row named only when it is bad (no message made per row).
                let config = config_of(m, row).or_else(|_| named_config(m, row, &format!("configs[{r}]")))?;
                out.distances.push(metric.distance(&m.forward(&config), &target));
                let meeting = m.self_collisions(&config)?.len();
                let obstacles = avoid.obstacles.map_or(0.0, |o| o.penalty(m, &config));
                out.penalties.push(obstacles + if itself { meeting as f64 } else { 0.0 });
                out.self_collision_free.push(meeting == 0);
            }
            Ok(out)
        })
    }

    /// The first collision of a configuration (checked), if any: the first
    /// module that meets the obstacles or, with `itself`, an earlier module.
    pub fn first_contact(
        &self,
        obstacles: Option<AnyObstacles<'_>>,
        config: &[i64],
        itself: bool,
    ) -> Result<Option<Contact>> {
        with_obstacles!(self, obstacles, |m, o| Avoid::new(o, itself).first_contact(m, &config_of(m, config)?))
    }

    /// Whether each module of a configuration (checked) meets the obstacles,
    /// every module tested.
    /// Without obstacles, none meets one.
    pub fn obstacle_contacts(&self, obstacles: Option<AnyObstacles<'_>>, config: &[i64]) -> Result<Vec<bool>> {
        with_obstacles!(self, obstacles, |m, o| {
            let config = config_of(m, config)?;
            Ok(o.map_or_else(|| vec![false; config.len()], |o| crate::obstacle::obstacle_contacts(o, m, &config)))
        })
    }

    /// The pairs `(k, i)` of modules of a configuration (checked) that meet
    /// (docs/algorithm.md §16), in ascending order of `(i, k)`.
    pub fn self_collisions(&self, config: &[i64]) -> Result<Vec<(usize, usize)>> {
        each_dim!(self, AnyManipulator, |m| m.self_collisions(&config_of(m, config)?))
    }

    /// The obstacles' penalty of a configuration (C* for a grid), plus with
    /// `itself` one per pair of modules that meet.
    pub fn penalty(&self, obstacles: Option<AnyObstacles<'_>>, config: &[i64], itself: bool) -> Result<f64> {
        with_obstacles!(self, obstacles, |m, o| Avoid::new(o, itself).penalty(m, &config_of(m, config)?))
    }

    /// The answer `config` (checked) gives to the problem of `target`, as
    /// [`crate::solve()`] measures its method's: for a method that runs
    /// outside the core (the GA), with its own loops and evaluations.
    pub fn measure(
        &self,
        target: &[f64],
        obstacles: Option<AnyObstacles<'_>>,
        config: &[i64],
        opts: &Options,
        evaluations: u64,
        seconds: f64,
    ) -> Result<AnySolution> {
        with_obstacles!(self, obstacles, |m, o| measure_d(m, o, target, config, opts, (evaluations, seconds)))
    }
}

impl AnyManipulator {
    /// The first of `n` evenly spaced instants of a step at which the chain
    /// collides by the ordinary tests ([`crate::plan::dense_collision`]):
    /// `(s, module, met)`, `met` None for an obstacle or the module met.
    pub fn dense_collision(
        &self,
        obstacles: Option<AnyObstacles<'_>>,
        itself: bool,
        config: &[i64],
        switches: &[(usize, usize)],
        n: usize,
    ) -> Result<Option<(f64, usize, Option<usize>)>> {
        with_obstacles!(self, obstacles, |m, o| {
            let config = config_of(m, config)?;
            let hit = crate::plan::dense_collision(m, &Avoid::new(o, itself), &config, switches, n)?;
            Ok(hit.map(|(s, i, met)| (s, i, if let crate::obstacle::Met::Module(k) = met { Some(k) } else { None })))
        })
    }

    /// The chain at instant `s` of a step ([`crate::plan::instant`]): its
    /// frames and corners flat, what each module meets.
    pub fn instant(
        &self,
        obstacles: Option<AnyObstacles<'_>>,
        itself: bool,
        config: &[i64],
        switches: &[(usize, usize)],
        s: f64,
    ) -> Result<AnyInstant> {
        with_obstacles!(self, obstacles, |m, o| {
            let at = crate::plan::instant(m, &Avoid::new(o, itself), &config_of(m, config)?, switches, s)?;
            Ok(AnyInstant {
                frames: flatten(at.frames),
                corners: at.corners.iter().map(|c| flat_points(c)).collect(),
                obstacle: at.obstacle,
                meeting: at.meeting,
            })
        })
    }

    /// The workspace map of the manipulator (docs/algorithm.md §18): avoiding
    /// the obstacles and, with `itself`, its own collisions, on `threads`
    /// threads while `watch` is called about every [`crate::WATCH_EVERY`].
    pub fn workspace(
        &self,
        obstacles: Option<AnyObstacles<'_>>,
        itself: bool,
        opts: &WorkspaceOptions,
        threads: usize,
        watch: &mut dyn FnMut(usize) -> bool,
    ) -> Result<Workspace> {
        with_obstacles!(self, obstacles, |m, o| workspace(m, &Avoid::new(o, itself), opts, threads, watch))
    }
}

/// [`crate::plan::Instant`] with flat frames and corners.
#[derive(Debug, Clone, PartialEq)]
pub struct AnyInstant {
    /// N + 1 flat `(d+1)²` matrices: each module's base frame, then the end frame.
    pub frames: Vec<f64>,
    /// Each module's corner points in its own base frame, flat.
    pub corners: Vec<Vec<f64>>,
    /// Whether each module meets the obstacles.
    pub obstacle: Vec<bool>,
    /// The pairs `(k, i)` of modules that meet, with `itself`.
    pub meeting: Vec<(usize, usize)>,
}

/// What [`AnyManipulator::evaluate`] measures of a batch of configurations.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The normalised distance of each end frame to the target.
    pub distances: Vec<f64>,
    /// What each configuration's collisions cost.
    pub penalties: Vec<f64>,
    /// Whether no two modules of each configuration meet.
    pub self_collision_free: Vec<bool>,
}

impl AnyGrid {
    /// A grid of `shape` (n per axis, 2 or 3 axes) from the C-order
    /// (`[ix, iy]` / `[ix, iy, iz]`) indices of its occupied cells. The shape
    /// and the cell count are checked before `occupied` is read or anything is
    /// allocated, so a grid too large is refused at once, whatever it holds.
    pub fn from_occupied(shape: &[usize], half_size: f64, occupied: impl IntoIterator<Item = usize>) -> Result<Self> {
        check_dim(shape.len()).map_err(|_| invalid!("occupancy must be a 2D or 3D array, got {}D", shape.len()))?;
        let n = shape[0];
        if shape.iter().any(|&s| s != n) {
            return Err(invalid!("occupancy must have the same size along every axis, got shape {shape:?}"));
        }
        if n == 0 || !n.is_multiple_of(2) {
            return Err(invalid!("occupancy must have an even, non-zero size along each axis, got shape {shape:?}"));
        }
        Ok(match shape.len() {
            2 => AnyGrid::D2(ObstacleGrid::from_cells(n, half_size, occupied)?),
            _ => AnyGrid::D3(ObstacleGrid::from_cells(n, half_size, occupied)?),
        })
    }

    /// The grid of `dim` axes and n cells per axis whose cells are packed 8
    /// a byte (`ObstacleGrid::from_packed`).
    pub fn from_packed(dim: usize, n: usize, half_size: f64, packed: &[u8]) -> Result<Self> {
        check_dim(dim)?;
        Ok(match dim {
            2 => AnyGrid::D2(ObstacleGrid::from_packed(n, half_size, packed)?),
            _ => AnyGrid::D3(ObstacleGrid::from_packed(n, half_size, packed)?),
        })
    }

    /// The cells packed 8 a byte (`ObstacleGrid::packed`).
    pub fn packed(&self) -> Result<Vec<u8>> {
        each_dim!(self, AnyGrid, |g| g.packed())
    }

    /// A benchmark field by name: "p", "s" or "empty".
    pub fn field(name: &str, dim: usize, n: usize, half_size: f64) -> Result<Self> {
        check_dim(dim)?;
        match (name, dim) {
            ("p", 2) => Ok(AnyGrid::D2(ObstacleGrid::p_field(n, half_size)?)),
            ("p", _) => Ok(AnyGrid::D3(ObstacleGrid::p_field(n, half_size)?)),
            ("s", 2) => Ok(AnyGrid::D2(ObstacleGrid::s_field(n, half_size)?)),
            ("s", _) => Ok(AnyGrid::D3(ObstacleGrid::s_field(n, half_size)?)),
            ("empty", 2) => Ok(AnyGrid::D2(ObstacleGrid::empty(n, half_size)?)),
            ("empty", _) => Ok(AnyGrid::D3(ObstacleGrid::empty(n, half_size)?)),
            _ => Err(invalid!("unknown field {name:?}: expected \"p\", \"s\" or \"empty\"")),
        }
    }

    /// 2 or 3.
    pub fn dim(&self) -> usize {
        match self {
            AnyGrid::D2(_) => 2,
            AnyGrid::D3(_) => 3,
        }
    }
    /// The divisions per axis.
    pub fn n(&self) -> usize {
        each_dim!(self, AnyGrid, |g| g.n())
    }
    /// h of the case space.
    pub fn half_size(&self) -> f64 {
        each_dim!(self, AnyGrid, |g| g.half_size())
    }
    /// The occupied cells as few rectangles (`ObstacleGrid::surface`): Q
    /// quads of four flat corner points each (an error on a stop request).
    pub fn surface(&self) -> Result<Vec<f64>> {
        each_dim!(self, AnyGrid, |g| Ok(g
            .surface()?
            .iter()
            .flat_map(|q| q.iter().flat_map(|p| p.iter().copied()))
            .collect()))
    }
    /// The faces a 3D picture draws (`ObstacleGrid::seen_faces`), as flat
    /// quads (solid, cut); `lo`, `hi`, `direction` 3 numbers, `samples` 3 a point.
    pub fn seen_faces(
        &self,
        lo: &[f64],
        hi: &[f64],
        cap: usize,
        direction: &[f64],
        samples: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let AnyGrid::D3(g) = self else {
            return Err(invalid!("seen faces are drawn of a 3D grid; this grid is {}D", self.dim()));
        };
        let one = |v: &[f64], what: &str| match points::<3>(v, what)?.as_slice() {
            [p] => Ok(*p),
            _ => Err(invalid!("{what} must be one point of 3 coordinates")),
        };
        let samples = points::<3>(samples, "samples")?;
        let (solid, cut) = g.seen_faces(one(lo, "lo")?, one(hi, "hi")?, cap, one(direction, "direction")?, &samples)?;
        let flat = |quads: Vec<crate::grid::Quad<3>>| {
            quads.iter().flat_map(|q| q.iter().flat_map(|p| p.iter().copied())).collect()
        };
        Ok((flat(solid), flat(cut)))
    }
    /// One bool per cell in C order (an error when the memory cannot be had,
    /// or on a stop request).
    pub fn occupancy(&self) -> Result<Vec<bool>> {
        each_dim!(self, AnyGrid, |g| g.try_occupancy())
    }
    /// The number of occupied cells.
    pub fn n_occupied(&self) -> usize {
        each_dim!(self, AnyGrid, |g| g.n_occupied())
    }
    /// Whether two grids have the same dimension, n and occupied cells
    /// (their half sizes aside).
    pub fn same_cells(&self, other: &AnyGrid) -> bool {
        match (self, other) {
            (AnyGrid::D2(a), AnyGrid::D2(b)) => a.same_cells(b),
            (AnyGrid::D3(a), AnyGrid::D3(b)) => a.same_cells(b),
            _ => false,
        }
    }
    /// The grid as the solvers see it.
    pub fn as_obstacles(&self) -> AnyObstacles<'_> {
        match self {
            AnyGrid::D2(g) => AnyObstacles::D2(g),
            AnyGrid::D3(g) => AnyObstacles::D3(g),
        }
    }
}

/// The plain distance D of [App. A] between two flat rigid frames of `dim`.
pub fn distance(dim: usize, g1: &[f64], g2: &[f64], l: f64) -> Result<f64> {
    check_dim(dim)?;
    check_l(l)?;
    fn d<const D: usize>(g1: &[f64], g2: &[f64], l: f64) -> Result<f64> {
        let (a, b) = (Frame::<D>::from_homogeneous(g1, "g1")?, Frame::<D>::from_homogeneous(g2, "g2")?);
        Ok(crate::frame::Metric::plain(l).distance(&a, &b))
    }
    match dim {
        2 => d::<2>(g1, g2, l),
        _ => d::<3>(g1, g2, l),
    }
}

/// A flat `(d+1)²` matrix read as a rigid frame the way the core reads a
/// target (a near-rigid one projected onto the nearest rigid transform,
/// docs/algorithm.md §1.1), flat; `what` names it in the error.
pub fn rigid_frame(dim: usize, g: &[f64], what: &str) -> Result<Vec<f64>> {
    check_dim(dim)?;
    match dim {
        2 => Ok(Frame::<2>::from_homogeneous(g, what)?.to_homogeneous()),
        _ => Ok(Frame::<3>::from_homogeneous(g, what)?.to_homogeneous()),
    }
}

/// The flat targets of a batch as the core steers to them: each read by
/// [`rigid_frame`] (`targets[i]` in the error), in memory reserved without
/// aborting.
pub fn steered(dim: usize, targets: &[f64]) -> Result<Vec<f64>> {
    check_dim(dim)?;
    let mut out = reserve(targets.len(), &|| "targets: the steered targets".to_string())?;
    for (i, g) in targets.chunks_exact((dim + 1) * (dim + 1)).enumerate() {
        out.extend(rigid_frame(dim, g, &format!("targets[{i}]"))?);
    }
    Ok(out)
}

/// [`AnyManipulator::measure`] in dimension D: `spent` is the method's
/// evaluations and seconds.
fn measure_d<const D: usize>(
    m: &Manipulator<D>,
    obstacles: Option<&dyn Obstacles<D>>,
    target: &[f64],
    config: &[i64],
    opts: &Options,
    spent: (u64, f64),
) -> Result<AnySolution> {
    let target = Frame::<D>::from_homogeneous(target, "target")?;
    let config = config_of(m, config)?;
    Ok(answer(m, &target, obstacles, opts, config, spent)?.map_frames(|g| g.to_homogeneous()))
}

impl AnyManipulator {
    /// Checks `K` flat targets of a batch (docs/algorithm.md §14) without
    /// solving them; a bad one is named `targets[i]`. Returns K.
    pub fn check_targets(&self, targets: &[f64]) -> Result<usize> {
        each_dim!(self, AnyManipulator, |m| count_targets(m, targets))
    }

    /// Solves target `i` of the flat `targets` with the seed `seeds[i]` on
    /// `threads` worker threads (0: one per core), the calling thread
    /// calling `watch` meanwhile (see [`crate::batch::solve_batch`]);
    /// `first` is the index of `targets[0]` in the caller's whole batch, for
    /// error messages.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_batch(
        &self,
        targets: &[f64],
        seeds: &[u64],
        obstacles: Option<AnyObstacles<'_>>,
        opts: &Options,
        threads: usize,
        first: usize,
        watch: &mut dyn FnMut(usize) -> bool,
    ) -> Result<crate::batch::Columns> {
        with_obstacles!(self, obstacles, |m, o| {
            crate::batch::solve_batch(m, &batch_targets(m, targets, first)?, seeds, o, opts, threads, watch)
        })
    }
}

/// [`crate::batch::targets`] of the manipulator's dimension (`m` fixes D).
fn batch_targets<const D: usize>(_m: &Manipulator<D>, targets: &[f64], first: usize) -> Result<Vec<Frame<D>>> {
    crate::batch::targets::<D>(targets, first)
}

/// Targets [`count_targets`] reads as frames at a time.
const CHECKED_TARGETS: usize = 4096;

/// The number of flat targets, each checked as [`batch_targets`] reads it,
/// a block at a time: nothing of the batch's size is kept, and Ctrl-C is
/// answered between blocks (10^7 targets take seconds).
fn count_targets<const D: usize>(m: &Manipulator<D>, targets: &[f64]) -> Result<usize> {
    let mut count = 0;
    for block in targets.chunks(CHECKED_TARGETS * (D + 1) * (D + 1)) {
        crate::interrupt::check()?;
        count += batch_targets(m, block, count)?.len();
    }
    Ok(count)
}

/// The swept tests of one manipulator's steps (docs/algorithm.md §17.3), of
/// either dimension: built once and kept, so that every plan of the
/// manipulator shares its switches' certified profiles.
pub enum AnySweeper {
    /// In two dimensions.
    D2(Sweeper<2>),
    /// In three dimensions.
    D3(Sweeper<3>),
}

/// A plan with its configurations and steps flat.
pub type AnyPlan = Plan;

/// A goal's flat answer, the plan to it and where the goal came from.
pub type FlatLeg = (AnySolution, AnyPlan, GoalOrigin);

impl AnyManipulator {
    /// The swept tests of this manipulator's steps.
    pub fn sweeper(&self) -> AnySweeper {
        match self {
            AnyManipulator::D2(m) => AnySweeper::D2(Sweeper::new(m)),
            AnyManipulator::D3(m) => AnySweeper::D3(Sweeper::new(m)),
        }
    }

    /// The connected components of the switch graph ([`planning::components`]):
    /// per configuration (mixed radix) its component's smallest index, -1
    /// when it collides.
    pub fn components(
        &self,
        sweeper: &AnySweeper,
        obstacles: Option<AnyObstacles<'_>>,
        itself: bool,
        margin: Option<f64>,
    ) -> Result<Vec<i64>> {
        with_sweeper!(self, sweeper, obstacles, |m, s, o| {
            let found = planning::components(m, s, &Avoid::new(o, itself), margin)?;
            Ok(found.into_iter().map(|l| l.map_or(-1, |k| k as i64)).collect())
        })
    }

    /// A switching plan from `start` to `goal` (docs/algorithm.md §17.4),
    /// avoiding the obstacles and, with `itself`, the chain itself; its
    /// switches tested by `sweeper` (this manipulator's).
    pub fn plan(
        &self,
        sweeper: &AnySweeper,
        obstacles: Option<AnyObstacles<'_>>,
        itself: bool,
        start: &[i64],
        goal: &[i64],
        opts: &PlanOptions,
    ) -> Result<AnyPlan> {
        with_sweeper!(self, sweeper, obstacles, |m, s, o| {
            let (start, goal) = (named_config(m, start, "start")?, named_config(m, goal, "goal")?);
            planning::plan(m, s, &Avoid::new(o, itself), &start, &goal, opts)
        })
    }

    /// The goal for a flat `target` chosen toward `start`
    /// ([`crate::goal::choose_goal`]), measured as a solve's answer, and
    /// where it came from.
    pub fn choose_goal(
        &self,
        obstacles: Option<AnyObstacles<'_>>,
        target: &[f64],
        start: &[i64],
        opts: &Options,
    ) -> Result<(AnySolution, GoalOrigin)> {
        with_obstacles!(self, obstacles, |m, o| {
            let target = Frame::from_homogeneous(target, "target")?;
            let (chosen, origin, _) = crate::goal::choose_goal(m, o, &target, &named_config(m, start, "start")?, opts)?;
            Ok((chosen.map_frames(|g| g.to_homogeneous()), origin))
        })
    }

    /// A goal for a flat `target` chosen with the plan from `start` in mind,
    /// the plan to it and where the goal came from
    /// ([`crate::goal::plan_to_target`]).
    pub fn plan_to_target(
        &self,
        sweeper: &AnySweeper,
        obstacles: Option<AnyObstacles<'_>>,
        target: &[f64],
        start: &[i64],
        opts: &Options,
        plan_opts: &PlanOptions,
    ) -> Result<FlatLeg> {
        with_sweeper!(self, sweeper, obstacles, |m, s, o| {
            let target = Frame::from_homogeneous(target, "target")?;
            let r = crate::goal::plan_to_target(m, s, o, &target, &named_config(m, start, "start")?, opts, plan_opts)?;
            Ok((r.solution.map_frames(|g| g.to_homogeneous()), r.plan, r.origin))
        })
    }

    /// A track of flat `targets` from `start` ([`crate::track::track`]):
    /// per target taken, its goal's answer, the plan to it and where the
    /// goal came from.
    pub fn track(
        &self,
        sweeper: &AnySweeper,
        obstacles: Option<AnyObstacles<'_>>,
        targets: &[f64],
        start: &[i64],
        opts: &Options,
        plan_opts: &PlanOptions,
    ) -> Result<Vec<FlatLeg>> {
        with_sweeper!(self, sweeper, obstacles, |m, s, o| {
            let targets = batch_targets(m, targets, 0)?;
            let t = crate::track::track(m, s, o, &targets, &named_config(m, start, "start")?, opts, plan_opts)?;
            let flat =
                |leg: crate::goal::Leg<_>| (leg.solution.map_frames(|g| g.to_homogeneous()), leg.plan, leg.origin);
            Ok(t.legs.into_iter().map(flat).collect())
        })
    }
}
