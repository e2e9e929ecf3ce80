//! Turning fuzz bytes into the numbers a user could pass.

/// Reads small integers and floats off the front of the fuzzer's bytes.
pub struct Input<'a>(pub &'a [u8]);

impl Input<'_> {
    /// A byte, 0 once the input is used up.
    pub fn byte(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }

    /// Any f64 (NaN, infinities and subnormals included), 0 once used up.
    pub fn float(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.byte();
        }
        f64::from_le_bytes(b)
    }

    /// A float that is mostly in a plausible range, sometimes anything.
    pub fn length(&mut self) -> f64 {
        match self.byte() % 4 {
            0 => self.float(),
            k => (self.byte() as f64 - 64.0) / 256.0 * k as f64,
        }
    }
}
