//! Reading a fuzzer's bytes as choices: every read succeeds (an exhausted input reads as
//! zeros), so any byte string is a valid program for the targets.

/// Numbers a master or a corrupted state might hand over: the ordinary ones the models run
/// with, the edges of the step-size check, and every kind of non-finite value.
const INTERESTING_F64: [f64; 24] = [
    0.0,
    1e-3,
    1e-3,
    2e-3,
    0.5,
    1.0,
    -1.0,
    10.0,
    -0.0,
    1e-9,
    -1e-3,
    0.1,
    3.0,
    100.0,
    1e6,
    -1e6,
    1e300,
    -1e300,
    f64::MIN_POSITIVE,
    5e-324,
    f64::MAX,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// A cursor over the input.
pub struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data, pos: 0 }
    }

    /// True once every byte has been read.
    pub fn is_empty(&self) -> bool {
        self.pos >= self.data.len()
    }

    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos = self.pos.saturating_add(1);
        b
    }

    pub fn bool(&mut self) -> bool {
        self.u8() & 1 == 1
    }

    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    /// `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        self.u8() as usize % n
    }

    /// One byte picks a value of [`INTERESTING_F64`]; a byte past the table reads the next 8
    /// bytes as raw bits, so every f64 is reachable.
    pub fn f64(&mut self) -> f64 {
        let sel = self.u8() as usize;
        match INTERESTING_F64.get(sel) {
            Some(v) => *v,
            None => {
                let mut b = [0u8; 8];
                for x in &mut b {
                    *x = self.u8();
                }
                f64::from_le_bytes(b)
            }
        }
    }

    /// The unread rest of the input.
    pub fn rest(&mut self) -> &'a [u8] {
        let r = self.data.get(self.pos..).unwrap_or(&[]);
        self.pos = self.data.len();
        r
    }
}

/// The bytes [`Bytes::f64`] reads back as `v` (for seed inputs): its table selector, or a
/// selector past the table and the raw bits.
pub fn f64_input(v: f64) -> Vec<u8> {
    match INTERESTING_F64
        .iter()
        .position(|x| x.to_bits() == v.to_bits())
    {
        Some(i) => vec![i as u8],
        None => {
            let mut out = vec![u8::MAX];
            out.extend_from_slice(&v.to_le_bytes());
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exhausted_input_reads_zeros_and_raw_bits_reach_any_f64() {
        let mut b = Bytes::new(&[]);
        assert_eq!(b.u32(), 0);
        assert_eq!(b.f64(), 0.0);
        let mut raw = vec![200u8];
        raw.extend_from_slice(&1.25f64.to_le_bytes());
        assert_eq!(Bytes::new(&raw).f64(), 1.25);
        assert!(Bytes::new(&f64_input(f64::NAN)).f64().is_nan());
        assert_eq!(f64_input(0.5), [4]);
        assert_eq!(Bytes::new(&f64_input(0.005)).f64(), 0.005);
    }
}
