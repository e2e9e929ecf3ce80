//! SplitMix64 and the draws of docs/algorithm.md §5, shared bit for bit with the reference.

/// The SplitMix64 generator of docs/algorithm.md §5.1; one drives a whole solve.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose state starts at `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits (one draw).
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform index in `0..n`; always consumes one draw, `below(1)` too.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }

    /// Fisher–Yates from the back, as docs/algorithm.md §5 orders the draws.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let k = self.below(i + 1);
            items.swap(i, k);
        }
    }

    /// Two distinct modules among `lo..n_modules` (at least two of them),
    /// returned in ascending order.
    pub fn random_pair(&mut self, lo: usize, n_modules: usize) -> (usize, usize) {
        let m = n_modules - lo;
        let a = lo + self.below(m);
        let mut b = lo + self.below(m - 1);
        if b >= a {
            b += 1;
        }
        (a.min(b), a.max(b))
    }

    /// `k` distinct modules among `lo..n_modules` (at least k of them),
    /// ascending: draw t picks among the `m - t` not yet chosen, counted
    /// upwards past the chosen ones. k = 2 draws as [`SplitMix64::random_pair`].
    pub fn random_set(&mut self, lo: usize, n_modules: usize, k: usize) -> Vec<usize> {
        let m = n_modules - lo;
        let mut chosen: Vec<usize> = Vec::with_capacity(k);
        for t in 0..k {
            let mut x = self.below(m - t);
            for &c in &chosen {
                if x >= c {
                    x += 1;
                }
            }
            let at = chosen.partition_point(|&c| c < x);
            chosen.insert(at, x);
        }
        chosen.into_iter().map(|x| x + lo).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // Published outputs of SplitMix64 seeded with 1234567.
        let mut r = SplitMix64::new(1234567);
        let want = [6457827717110365317u64, 3203168211198807973, 9817491932198370423];
        for w in want {
            assert_eq!(r.next_u64(), w);
        }
    }

    #[test]
    fn random_sets_of_two_are_random_pairs() {
        let (mut a, mut b) = (SplitMix64::new(11), SplitMix64::new(11));
        for lo in 0..5 {
            let (x, y) = a.random_pair(lo, 9);
            assert_eq!(b.random_set(lo, 9, 2), vec![x, y]);
        }
        for _ in 0..500 {
            let s = a.random_set(2, 9, 4);
            assert!(s.windows(2).all(|w| w[0] < w[1]) && s[0] >= 2 && s[3] < 9, "{s:?}");
        }
        assert_eq!(a.random_set(3, 6, 3), vec![3, 4, 5]);
    }

    #[test]
    fn pairs_are_distinct_and_in_range() {
        let mut r = SplitMix64::new(7);
        for _ in 0..1000 {
            let (a, b) = r.random_pair(3, 9);
            assert!(3 <= a && a < b && b < 9);
        }
        let mut v: Vec<usize> = (0..10).collect();
        r.shuffle(&mut v);
        let mut s = v.clone();
        s.sort();
        assert_eq!(s, (0..10).collect::<Vec<_>>());
    }
}
