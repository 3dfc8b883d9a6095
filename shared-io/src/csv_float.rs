//! trajectory.csv's numbers, written exactly as Rust's `{}` writes an `f64` (the shortest digits
//! that read back to the same value, in plain decimal notation: `1`, `0.25`, `-0`,
//! `0.0000001`) but about five times faster: the shortest digits come from zmij (Schubfach;
//! the same digits as Ryū, in about half the time), and only their placement is done here. A
//! row has ~15 numbers and both processes write one per step, so with `format!` the CSV was
//! most of a lockstep step's instructions.

use std::io::Write;

/// Writes `v` as `write!(w, "{v}")` would.
#[inline]
pub fn write_f64(w: &mut impl Write, v: f64) -> std::io::Result<()> {
    if !v.is_finite() || may_tie(v) {
        return write!(w, "{v}");
    }
    let mut digits = zmij::Buffer::new();
    let text = digits.format_finite(v).as_bytes();
    // zmij writes plain decimals when its shortest digits D place the point at 10^kk with
    // -5 < kk <= 16, i.e. for 1e-5 <= |v| < 1e16 (no double below 1e-5 or 1e16 has shortest
    // digits at or above them: both bounds lie inside or at their own double's rounding
    // interval), as `{}` does, except that it ends an integer with ".0"; only the exponent forms
    // (`1.5e-7`, `1e+16`) need placing. A comparison instead of a search for the `e`.
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        let text = text.strip_suffix(b".0").unwrap_or(text);
        return w.write_all(text);
    }
    let mut out = [0u8; 400];
    let n = place(text, &mut out);
    w.write_all(&out[..n])
}

/// Whether `v` could lie exactly halfway between two shortest candidates, where zmij (like
/// Ryū) rounds to even and `{}` rounds up: only when its exact decimal expansion has at most 18
/// significant digits. With v = m·2^e, m odd: for e < 0 the expansion is m·5^(−e) / 10^(−e), an odd
/// integer's digits, so at most 18 of them needs −e ≤ 25 and m·5^(−e) < 10^18; integers
/// (e ≥ 0) are left to `{}` too. A trajectory's values almost never take that path.
#[inline]
fn may_tie(v: f64) -> bool {
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (mut m, mut e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    if m == 0 {
        return true;
    }
    let zeros = m.trailing_zeros();
    m >>= zeros;
    e += zeros as i32;
    if e >= 0 {
        return true;
    }
    if -e > 25 {
        return false;
    }
    u128::from(m) * 5u128.pow((-e) as u32) < 1_000_000_000_000_000_000
}

/// Rewrites zmij's notation (`1.0`, `1.5e-7`, `1e+30`, `-0.0`, `123.456`) into `{}`'s; returns
/// the length written to `out` (enough: at most a sign, `0.`, 323 zeros and 17 digits).
fn place(text: &[u8], out: &mut [u8; 400]) -> usize {
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    let (mantissa, exp) = match text.iter().position(|&c| c == b'e') {
        Some(i) => (&text[..i], parse_exp(&text[i + 1..])),
        None => (text, 0),
    };
    // the value is 0.D × 10^point with D the significant digits
    let mut digits = [0u8; 24];
    let mut len = 0;
    let mut point = 0i32;
    let mut before_dot = true;
    let mut leading = true;
    for &c in mantissa {
        if c == b'.' {
            before_dot = false;
            continue;
        }
        if leading && c == b'0' {
            if !before_dot {
                point -= 1;
            }
            continue;
        }
        leading = false;
        if before_dot {
            point += 1;
        }
        digits[len] = c;
        len += 1;
    }
    while len > 0 && digits[len - 1] == b'0' {
        len -= 1;
    }
    let point = point + exp;
    let mut n = 0;
    let mut put = |c: u8| {
        out[n] = c;
        n += 1;
    };
    if negative {
        put(b'-');
    }
    let d = &digits[..len];
    if len == 0 {
        put(b'0');
    } else if point <= 0 {
        put(b'0');
        put(b'.');
        (0..-point).for_each(|_| put(b'0'));
        d.iter().for_each(|&c| put(c));
    } else if (point as usize) < len {
        let (int, frac) = d.split_at(point as usize);
        int.iter().for_each(|&c| put(c));
        put(b'.');
        frac.iter().for_each(|&c| put(c));
    } else {
        d.iter().for_each(|&c| put(c));
        (len..point as usize).for_each(|_| put(b'0'));
    }
    n
}

fn parse_exp(s: &[u8]) -> i32 {
    let (sign, s) = match s.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, s),
    };
    sign * s
        .iter()
        .fold(0i32, |acc, &c| acc * 10 + i32::from(c - b'0'))
}

#[cfg(test)]
mod tests {
    use super::{may_tie, write_f64};

    fn ours(v: f64) -> String {
        let mut b = Vec::new();
        write_f64(&mut b, v).unwrap();
        String::from_utf8(b).unwrap()
    }

    #[test]
    fn every_number_reads_as_rusts_display_writes_it() {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.25,
            1e-7,
            1.5e-7,
            123456.0,
            1e15,
            1e16,
            1e17,
            1e21,
            1e22,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::EPSILON,
            0.001234,
            1234e-6,
            0.000012345,
            // the bounds of zmij's plain notation and their neighbours
            1e-5,
            -1e-5,
            f64::from_bits(1e-5f64.to_bits() - 1),
            f64::from_bits(1e-5f64.to_bits() + 1),
            f64::from_bits(1e16f64.to_bits() - 1),
            f64::from_bits(1e16f64.to_bits() + 1),
            0.0001,
            9.999999999999999e-6,
            1e23,
            std::f64::consts::PI,
            // exact ties between two shortest candidates (zmij: to even, `{}`: up)
            f64::from_bits(0x4318_0467_b3a7_ed6d),
            1.0 + 2f64.powi(-17),
            3.0 + 2f64.powi(-16),
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for v in special {
            assert_eq!(ours(v), format!("{v}"), "{v:e}");
        }
        // random bit patterns (every exponent) and values like a trajectory's
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for i in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = if i % 2 == 0 {
                f64::from_bits(x)
            } else {
                (x >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0
            };
            assert_eq!(ours(v), format!("{v}"), "bits {:#x}", v.to_bits());
        }
    }

    #[test]
    fn a_trajectorys_numbers_take_the_fast_path() {
        let slow = (1..10_000)
            .map(|k| (k as f64 * 1e-3).sin() * 0.9)
            .filter(|&v| may_tie(v))
            .count();
        assert!(slow < 10, "{slow} of 9999 sin values left to format!");
        assert!(may_tie(0.0) && may_tie(2.0) && may_tie(0.5) && !may_tie(0.1));
    }
}
