//! The tie rule of every search (docs/algorithm.md §6.2): candidates are
//! scanned in a fixed order, the first is the incumbent, and a later one wins
//! only if its value is lower by more than [`TIE`], so that float noise
//! between implementations never decides a tie.

/// Candidates whose values differ by at most this are ties (docs/algorithm.md §6).
pub const TIE: f64 = 1e-12;

/// The least value seen in scan order: the first candidate is the incumbent
/// and a later one wins only if lower by more than [`TIE`], so float noise
/// never decides a tie.
#[derive(Debug, Clone, Copy, Default)]
pub struct Least<T>(Option<(T, f64)>);

impl<T: Copy> Least<T> {
    #[inline]
    pub fn offer(&mut self, item: T, value: f64) {
        match self.0 {
            Some((_, incumbent)) if !(value < incumbent - TIE) => {}
            _ => self.0 = Some((item, value)),
        }
    }
    /// The value a candidate must be below to win, once there is an incumbent.
    #[inline]
    pub fn bar(&self) -> Option<f64> {
        self.0.map(|(_, incumbent)| incumbent - TIE)
    }

    /// The winner; every search offers at least one candidate.
    pub fn item(&self) -> T {
        self.0.expect("a search offers at least one candidate").0
    }
}
