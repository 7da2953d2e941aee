//! [`Shortest`]: an `f32` printed exactly as Rust's `Display` prints it (shortest digits that
//! read back to the same bits, never an exponent), from ryu's digits instead of core's float
//! formatting, whose bignum fallback would link panic paths into the firmware.
//!
//! Its own module because everything that prints a float without `std` needs it: the text
//! summary ([`crate::summary`]) and the errors that quote a number ([`crate::classify`],
//! [`crate::library`]), none of which should depend on each other for it.

use core::fmt::{Display, Write};

/// Displays an `f32` exactly as `{}` does (`0.0000001`, `12345680000`, `-0`, `NaN`, `inf`;
/// width and precision flags are ignored), without core's float formatting.
#[derive(Clone, Copy, Debug)]
pub struct Shortest(pub f32);

impl Display for Shortest {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let x = self.0;
        if x.is_nan() {
            return f.write_str("NaN");
        }
        if x.is_sign_negative() {
            f.write_char('-')?;
        }
        if x.is_infinite() {
            return f.write_str("inf");
        }
        if x == 0.0 {
            return f.write_char('0');
        }
        let (digits, point) = decimal_digits(x.abs());
        let digits = digits.as_bytes();
        let (len, point) = (digits.len(), point);
        // `value = 0.DIGITS x 10^point`; `digits` has no leading or trailing zeros.
        if point <= 0 {
            f.write_str("0.")?;
            for _ in 0..-point {
                f.write_char('0')?;
            }
            write_ascii(f, digits)
        } else if point as usize >= len {
            write_ascii(f, digits)?;
            for _ in len..point as usize {
                f.write_char('0')?;
            }
            Ok(())
        } else {
            let (int, frac) = digits.split_at(point as usize);
            write_ascii(f, int)?;
            f.write_char('.')?;
            write_ascii(f, frac)
        }
    }
}

fn write_ascii(f: &mut core::fmt::Formatter<'_>, digits: &[u8]) -> core::fmt::Result {
    for &d in digits {
        f.write_char(d as char)?;
    }
    Ok(())
}

/// Significant digits of `x > 0` (finite) without leading or trailing zeros, and the decimal
/// exponent `point` with `x = 0.DIGITS x 10^point`.
///
/// ryu gives the shortest digits that read back to `x`, the closest of them to `x`. When two are
/// equally close (`x` lies exactly halfway, e.g. 4093686.25 between 4093686.2 and 4093686.3) ryu
/// takes the even one and Rust's `Display` the larger one; the tie is detected exactly here and
/// resolved the way `Display` does.
fn decimal_digits(x: f32) -> (Digits, i32) {
    let mut buf = ryu::Buffer::new();
    let (mut value, len, point) = parse_ryu(buf.format_finite(x));
    if is_tie(x, value, point - len as i32) {
        value += 1;
    }
    let digits = Digits::of(value);
    // Rounding up can carry into a new leading digit (9.5 -> 10).
    let point = point + (digits.len as i32 + digits.trailing as i32 - len as i32);
    (digits, point)
}

/// ryu's text (`1.5e-7`, `0.001234`, `12340000000.0`, `1e30`) as the integer of its significant
/// digits, their count and `point` (`x = 0.DIGITS x 10^point`).
fn parse_ryu(text: &str) -> (u64, usize, i32) {
    let (mantissa, exponent) = match text.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (text, 0),
    };
    let (mut value, mut len, mut zeros) = (0u64, 0usize, 0usize);
    let (mut before_point, mut seen_point, mut leading) = (0i32, false, 0i32);
    for b in mantissa.bytes() {
        match b {
            b'.' => seen_point = true,
            b'0'..=b'9' => {
                if !seen_point {
                    before_point += 1;
                }
                if len == 0 && b == b'0' {
                    leading += 1;
                } else if b == b'0' {
                    zeros += 1;
                } else {
                    // Zeros between significant digits are significant.
                    for _ in 0..=zeros {
                        value = value.wrapping_mul(10);
                        len += 1;
                    }
                    zeros = 0;
                    value = value.wrapping_add((b - b'0') as u64);
                }
            }
            _ => {}
        }
    }
    (value, len, exponent + before_point - leading)
}

/// True when `x` is exactly `(digits + 1/2) x 10^q`. With `x = m 2^e` (m = odd_m 2^t) that is
/// `odd_m 2^(t+e+1) = (2 digits + 1) 2^q 5^q`: the powers of two must agree (`t + e + 1 = q`)
/// and the odd parts `odd_m 5^-q = 2 digits + 1` (q < 0) or `odd_m = (2 digits + 1) 5^q`.
fn is_tie(x: f32, digits: u64, q: i32) -> bool {
    let bits = x.to_bits();
    let (frac, exp) = (bits & 0x7f_ffff, ((bits >> 23) & 0xff) as i32);
    let (m, e) = if exp == 0 {
        (frac, -149)
    } else {
        (frac | 0x80_0000, exp - 150)
    };
    if m == 0 {
        return false;
    }
    let t = m.trailing_zeros() as i32;
    if t + e + 1 != q {
        return false;
    }
    let pow5 = |n: i32| -> Option<u64> { (0..n).try_fold(1u64, |p, _| p.checked_mul(5)) };
    let odd_m = (m >> t) as u64;
    let half = digits.checked_mul(2).and_then(|d| d.checked_add(1));
    let (lhs, rhs) = if q < 0 {
        (pow5(-q).and_then(|p| p.checked_mul(odd_m)), half)
    } else {
        (Some(odd_m), pow5(q).and_then(|p| half?.checked_mul(p)))
    };
    matches!((lhs, rhs), (Some(l), Some(r)) if l == r)
}

/// The decimal digits of an integer without its trailing zeros (at most 20).
#[derive(Default)]
struct Digits {
    bytes: [u8; 20],
    len: usize,
    /// Trailing zeros dropped.
    trailing: usize,
}

impl Digits {
    fn of(mut value: u64) -> Self {
        let mut d = Digits::default();
        while value > 0 && value.is_multiple_of(10) {
            value /= 10;
            d.trailing += 1;
        }
        let mut rev = [0u8; 20];
        let mut n = 0;
        while value > 0 && n < rev.len() {
            if let Some(slot) = rev.get_mut(n) {
                *slot = b'0' + (value % 10) as u8;
            }
            value /= 10;
            n += 1;
        }
        for (dst, src) in d.bytes.iter_mut().zip(rev.iter().take(n).rev()) {
            *dst = *src;
        }
        d.len = n;
        d
    }

    fn as_bytes(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or(&[])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The oracle is core's `Display` for `f32`: special values, powers of ten around every
    /// switch of ryu's layout, and seeded random bit patterns over the whole range.
    #[test]
    fn shortest_prints_what_display_prints() {
        use rand::{Rng, SeedableRng};
        let check = |x: f32| {
            assert_eq!(
                Shortest(x).to_string(),
                x.to_string(),
                "bits {:08x}",
                x.to_bits()
            );
        };
        for x in [
            0.0f32,
            -0.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MIN_POSITIVE,
            f32::from_bits(1),
            f32::MAX,
            f32::MIN,
            f32::EPSILON,
            1.0,
            0.1,
            0.3,
            1e-7,
            123456790.0,
            16777216.0,
        ] {
            check(x);
        }
        for e in -46..=39 {
            let p = libm::powf(10.0, e as f32);
            for x in [p, p * 1.5, p * 9.999_999, -p] {
                check(x);
                check(f32::from_bits(x.to_bits() + 1));
            }
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(77);
        for _ in 0..2_000_000 {
            check(f32::from_bits(rng.random::<u32>()));
        }
        for _ in 0..200_000 {
            check(rng.random_range(0.0f32..10.0));
        }
    }

    /// Every one of the 2^32 bit patterns (minutes on one core):
    /// `cargo test --release -p classifier-core --lib -- --ignored every_f32`.
    #[test]
    #[ignore]
    fn shortest_prints_what_display_prints_for_every_f32() {
        let mut s = String::new();
        for bits in 0..=u32::MAX {
            let x = f32::from_bits(bits);
            s.clear();
            write!(s, "{}", Shortest(x)).unwrap();
            assert_eq!(s, x.to_string(), "bits {bits:08x}");
        }
    }
}
