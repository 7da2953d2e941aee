//! `f32` with a fixed number of decimals, the text of Rust's `{:.N}` without core's float
//! formatting.
//!
//! `classifier file --array` prints its estimates as `{:.3}`, `{:.1}`, `{:.4}`; the firmware must
//! print the same text, and core's fixed-precision float formatting links its bignum fallback,
//! whose indexing and assertions are panic paths (see [`crate::shortest`] for the shortest
//! form). [`Fixed`] computes the same digits exactly: the value is `m 2^e` with `m < 2^24`, so
//! its fraction scaled by `10^N` (N <= 4) fits 64 bits, is rounded half to even as core rounds,
//! and a value of 2^23 or more is an integer written from 16-bit limbs. No allocation, no
//! 64-bit division, no panics.

use core::fmt::{self, Display, Write};

/// Most decimals [`Fixed`] writes; more are written as this many.
pub const MAX_DECIMALS: usize = 4;

/// `Display` of `self.0` with `self.1` decimals (at most [`MAX_DECIMALS`]): the text of
/// `format!("{:.N}", x)` for every `f32` (`NaN`, `inf`, `-inf`, `-0.000` included).
#[derive(Clone, Copy, Debug)]
pub struct Fixed(pub f32, pub usize);

impl Display for Fixed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_fixed(f, self.0, self.1.min(MAX_DECIMALS))
    }
}

const POW10: [u32; MAX_DECIMALS + 1] = [1, 10, 100, 1000, 10_000];

fn write_fixed<W: Write + ?Sized>(w: &mut W, x: f32, decimals: usize) -> fmt::Result {
    if x.is_nan() {
        return w.write_str("NaN");
    }
    if x.is_sign_negative() {
        w.write_char('-')?;
    }
    if x.is_infinite() {
        return w.write_str("inf");
    }
    let bits = x.to_bits();
    let exponent = ((bits >> 23) & 0xff) as i32;
    let fraction = bits & 0x007f_ffff;
    // x = m 2^e exactly.
    let (m, e) = if exponent == 0 {
        (fraction, -149)
    } else {
        (fraction | 0x0080_0000, exponent - 150)
    };
    let scale = POW10.get(decimals).copied().unwrap_or(1);
    if e >= 0 {
        write_integer(w, m, e as u32)?;
        return write_fraction(w, 0, decimals);
    }
    let k = e.unsigned_abs();
    let whole = m.checked_shr(k).unwrap_or(0);
    let below = if k >= 32 { m } else { m & ((1u32 << k) - 1) };
    // The fraction below / 2^k in units of 10^-decimals, rounded half to even.
    let scaled = below as u64 * scale as u64;
    let (mut digits, rest, half) = if k >= 64 {
        // scaled < 2^38 <= 2^(k - 1): rounds to zero.
        (0u64, scaled, u64::MAX)
    } else {
        (scaled >> k, scaled & ((1u64 << k) - 1), 1u64 << (k - 1))
    };
    let last_odd = if decimals == 0 {
        whole & 1 == 1
    } else {
        digits & 1 == 1
    };
    if rest > half || (rest == half && last_odd) {
        digits += 1;
    }
    let (whole, digits) = if digits >= scale as u64 {
        (whole as u64 + 1, 0)
    } else {
        (whole as u64, digits as u32)
    };
    write_u64(w, whole)?;
    write_fraction(w, digits, decimals)
}

/// `.` and `digits` zero-padded to `decimals` places (nothing for none).
fn write_fraction<W: Write + ?Sized>(w: &mut W, digits: u32, decimals: usize) -> fmt::Result {
    if decimals == 0 {
        return Ok(());
    }
    w.write_char('.')?;
    let mut buf = [b'0'; MAX_DECIMALS];
    let mut d = digits;
    for slot in buf.iter_mut().take(decimals).rev() {
        *slot = b'0' + (d % 10) as u8;
        d /= 10;
    }
    for &b in buf.iter().take(decimals) {
        w.write_char(b as char)?;
    }
    Ok(())
}

/// `n` (below 2^34 here) in decimal, by 32-bit divisions only.
fn write_u64<W: Write + ?Sized>(w: &mut W, n: u64) -> fmt::Result {
    let limbs = [
        (n >> 48) as u16,
        (n >> 32) as u16,
        (n >> 16) as u16,
        n as u16,
    ];
    write_limbs(w, limbs)
}

/// `m 2^shift` (below 2^128) in decimal.
fn write_integer<W: Write + ?Sized>(w: &mut W, m: u32, shift: u32) -> fmt::Result {
    // Big-endian 16-bit limbs of m << shift.
    let mut limbs = [0u16; 8];
    let (limb, bit) = ((shift / 16) as usize, shift % 16);
    let wide = (m as u64) << bit;
    for i in 0..3 {
        let from_end = limb + i;
        if let Some(slot) = from_end
            .checked_add(1)
            .and_then(|j| limbs.len().checked_sub(j))
            .and_then(|j| limbs.get_mut(j))
        {
            *slot = (wide >> (16 * i)) as u16;
        }
    }
    write_limbs(w, limbs)
}

/// The number whose big-endian 16-bit limbs are `limbs`, in decimal: repeated division by
/// 10^4 (each step's dividend `rest * 2^16 + limb` is below 10^4 2^16 < 2^32).
fn write_limbs<W: Write + ?Sized, const L: usize>(w: &mut W, mut limbs: [u16; L]) -> fmt::Result {
    // 4 digits per chunk; 2^128 has 39 digits.
    let mut chunks = [0u16; 10];
    let mut n = 0;
    while limbs.iter().any(|&l| l != 0) && n < chunks.len() {
        let mut rest = 0u32;
        for l in limbs.iter_mut() {
            let dividend = (rest << 16) | *l as u32;
            *l = (dividend / 10_000) as u16;
            rest = dividend % 10_000;
        }
        if let Some(c) = chunks.get_mut(n) {
            *c = rest as u16;
        }
        n += 1;
    }
    if n == 0 {
        return w.write_char('0');
    }
    let mut first = true;
    for &chunk in chunks.iter().take(n).rev() {
        let mut buf = [0u8; 4];
        let mut d = chunk;
        for slot in buf.iter_mut().rev() {
            *slot = b'0' + (d % 10) as u8;
            d /= 10;
        }
        let skip = if first {
            buf.iter().take(3).take_while(|&&b| b == b'0').count()
        } else {
            0
        };
        first = false;
        for &b in buf.iter().skip(skip) {
            w.write_char(b as char)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn check(x: f32) {
        for d in 0..=MAX_DECIMALS {
            let want = format!("{x:.d$}");
            let got = Fixed(x, d).to_string();
            assert_eq!(got, want, "{x:e} ({:#010x}) with {d} decimals", x.to_bits());
        }
    }

    /// The oracle is core's own `{:.N}`: random bit patterns over every exponent, exact ties
    /// of every decimal (half-to-even), the carries into the integer part, and the edges.
    #[test]
    fn matches_core_formatting_for_every_kind_of_f32() {
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        for _ in 0..300_000 {
            check(f32::from_bits(rng.random()));
        }
        for _ in 0..100_000 {
            // Values the array line prints: h, yaw, strength, distances.
            check(rng.random_range(-200.0f32..200.0));
        }
        for n in 0..20_000u32 {
            // Ties: (2n + 1) / 2^j for j up to 5 decimals' worth of bits.
            for j in 1..=16 {
                check((2 * n + 1) as f32 / (1u32 << j) as f32);
                check(-((2 * n + 1) as f32) / (1u32 << j) as f32);
            }
        }
        for x in [
            0.0,
            -0.0,
            0.5,
            1.5,
            2.5,
            9.99995,
            0.999_95,
            f32::MIN_POSITIVE,
            1e-45,
            8_388_608.0,
            16_777_215.0,
            1e20,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
        ] {
            check(x);
        }
    }

    #[test]
    fn more_decimals_than_supported_are_written_as_the_most() {
        assert_eq!(Fixed(0.123_456, 9).to_string(), "0.1235");
    }
}
