//! Escaping [2.2.3], [3.2 C]: re-choose the posterior module so that the
//! first collision module stops colliding, keeping the end near the target.

use crate::frame::Frame;
use crate::least::Least;

use super::Search;
use crate::obstacle::Obstacles;

impl<const D: usize> Search<'_, D> {
    /// Sets module `m_pos` to the configuration of least
    /// `E = D(end frame, target) + weight · COL` [Eq. (1)], where COL tells
    /// whether module `m_col` collides; every module is decided.
    pub fn escape<O: Obstacles<D> + ?Sized>(&mut self, obstacles: &O, m_col: usize, m_pos: usize, weight: f64) {
        debug_assert!(m_pos < m_col);
        let n = self.m.n_modules();
        let prefix = self.product(0..m_pos);
        let middle = self.product(m_pos + 1..m_col);
        let suffix = self.product(m_col..n);
        let colliding = &self.m.modules()[m_col];
        let j_col = self.state[m_col].expect("every module is decided");
        let posterior = &self.m.modules()[m_pos];
        self.evaluations += posterior.n_configs() as u64;
        let mut best = Least::default();
        for j in 0..posterior.n_configs() {
            let base: Frame<D> = prefix.compose(posterior.frame(j)).compose(&middle);
            let col = if obstacles.collides(&base, colliding, j_col) { 1.0 } else { 0.0 };
            let e = self.metric.distance(&base.compose(&suffix), &self.target) + weight * col;
            best.offer(j, e);
        }
        self.state[m_pos] = Some(best.item());
    }
}
