//! Escaping [2.2.3], [3.2 C]: re-choose the posterior module so that the
//! first collision module stops colliding, keeping the end near the target.

use crate::frame::Frame;
use crate::least::Least;
use crate::obstacle::{Avoid, Obstacles};

use super::Search;

impl<const D: usize> Search<'_, D> {
    /// Sets module `m_pos` to the configuration of least
    /// `E = D(end frame, target) + weight · COL` [Eq. (1)], where COL tells
    /// whether module `m_col` collides (with an obstacle or, when `avoid`
    /// says so, an earlier module); every module is decided.
    pub fn escape<O: Obstacles<D> + ?Sized>(
        &mut self,
        avoid: &Avoid<'_, D, O>,
        m_col: usize,
        m_pos: usize,
        weight: f64,
    ) {
        debug_assert!(m_pos < m_col);
        let n = self.m.n_modules();
        let prefix = self.product(0..m_pos);
        let middle = self.product(m_pos + 1..m_col);
        let suffix = self.product(m_col..n);
        let j_col = self.state[m_col].expect("every module is decided");
        let posterior = &self.m.modules()[m_pos];
        // With self-collision: the base frames of the modules before m_col,
        // those after the posterior recomputed for each of its configurations.
        let config = self.config();
        let mut bases = if avoid.itself { self.m.module_frames(&config) } else { Vec::new() };
        self.evaluations += posterior.n_configs() as u64;
        let mut best = Least::default();
        for j in 0..posterior.n_configs() {
            let base: Frame<D> = prefix.compose(posterior.frame(j)).compose(&middle);
            if avoid.itself {
                bases[m_pos + 1] = bases[m_pos].compose(posterior.frame(j));
                for k in m_pos + 2..m_col {
                    bases[k] = bases[k - 1].compose(self.m.modules()[k - 1].frame(config[k - 1]));
                }
            }
            let placed = |k: usize| (bases[k], if k == m_pos { j } else { config[k] });
            let col = if avoid.module_collides(self.m, m_col, j_col, &base, placed) { 1.0 } else { 0.0 };
            let e = self.metric.distance(&base.compose(&suffix), &self.target) + weight * col;
            best.offer(j, e);
        }
        self.state[m_pos] = Some(best.item());
    }
}
