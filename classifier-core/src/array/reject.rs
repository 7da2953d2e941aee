//! The array's no-wake rule: an input whose signal does not travel along the body as a wake
//! does is `unknown`, whatever the kNN votes.
//!
//! Physics: a street passes the body as a travelling wave of the street's wavelength (the
//! strip period, comparable with the body's length), so along one flank the fundamental at a
//! pore further aft lags the one ahead of it by `2 pi dx / lambda`, the second harmonic by
//! twice that, and every pore of the flank hears the street's line. What is not a
//! wake does not travel: the body's own vibration or a pump moves every pore in phase (lag
//! 0, an infinite apparent wavelength), independent noise, drifts or a lone live sensor give
//! lags of any angle. A wake's fundamental also lies in a band the envelope's streets fill
//! (a slow drift reads as a line near zero frequency).
//!
//! What is read: the healthy velocity channels on the lead channel's flank (the one nearest
//! the wake), in order of their place along the chord: their fundamentals' complex amplitudes
//! ([`ArrayFeatures::phasors`]) and the share of each channel's variance they hold. Nothing is
//! allocated and no trigonometry beyond one sine and cosine per pair is needed: lags are
//! compared as unit complex numbers.

use super::demod::{Phasor, modulus, unit_cross};
use super::features::ArrayFeatures;
use super::header::{ArrayChannel, WakeSide};
use crate::config::ARRAY_MAX_CHANNELS;
use crate::features::periodicity::sin_cos;

/// Most consecutive pairs one flank can give.
pub const MAX_PAIRS: usize = ARRAY_MAX_CHANNELS - 1;

/// One pair of consecutive velocity channels on the lead's flank.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pair {
    /// Distance along the chord, aft minus fore (x / c).
    pub dx: f32,
    /// `A_fore conj(A_aft) / |.|`: the fundamental's lag of the aft channel (0 when either is
    /// silent).
    pub lag: Phasor,
    /// The weaker channel's fundamental over its reference scale.
    pub level: f32,
    /// The lower of the two channels' [`coherence`].
    pub coherence: f32,
}

/// The share of a channel's variance in its fundamental, `|A|^2 / (2 std^2)`: near 1 for a
/// channel a street passes close by, a few thousandths for noise (the Hann window's
/// equivalent bandwidth over the window), 0 for a silent or faulty one.
pub fn coherence(a: Phasor, std: f32) -> f32 {
    let var = std * std;
    let c = (a[0] * a[0] + a[1] * a[1]) / (2.0 * var);
    if c.is_finite() { c } else { 0.0 }
}

/// What the rule reads of one window.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Travel {
    /// Pairs found (`pair[..pairs]`).
    pub pairs: usize,
    /// The pairs, fore to aft.
    pub pair: [Pair; MAX_PAIRS],
    /// Places of velocity channels on the lead's flank in the list, healthy or not.
    pub flank_channels: usize,
    /// The lead channel's [`coherence`].
    pub lead_coherence: f32,
    /// The second largest [`coherence`] of the healthy velocity channels on the lead's flank
    /// (0 with fewer than two): does another channel hear the lead's line?
    pub second_coherence: f32,
}

/// The place along the chord of a velocity channel (`u:X:SIDE`), on its flank.
fn place(ch: &ArrayChannel) -> Option<(WakeSide, f32)> {
    if !ch.velocity {
        return None;
    }
    let (side, rest) = ch.flank()?;
    Some((side, parse_unsigned(rest.strip_prefix("u:")?)?))
}

/// A decimal `D[.D]` without exponent or sign (a channel's place), `None` otherwise.
fn parse_unsigned(text: &str) -> Option<f32> {
    let (int, frac) = match text.split_once('.') {
        Some((i, f)) => (i, f),
        None => (text, ""),
    };
    if int.is_empty() && frac.is_empty() {
        return None;
    }
    let mut value = 0.0f32;
    for b in int.bytes() {
        value = 10.0 * value + f32::from(digit(b)?);
    }
    let mut unit = 0.1f32;
    for b in frac.bytes() {
        value += unit * f32::from(digit(b)?);
        unit *= 0.1;
    }
    Some(value)
}

fn digit(b: u8) -> Option<u8> {
    b.is_ascii_digit().then(|| b - b'0')
}

/// The pairs of consecutive healthy velocity channels on the lead's flank of `features`
/// (channels `channels`, the library's list).
pub fn travel(channels: &[ArrayChannel], features: &ArrayFeatures) -> Travel {
    let mut out = Travel::default();
    let Some((flank, _)) = channels.get(features.lead).and_then(ArrayChannel::flank) else {
        return out;
    };
    // The flank's channels sorted by place (insertion into a fixed list).
    let mut order = [(0usize, 0.0f32); ARRAY_MAX_CHANNELS];
    let mut n = 0usize;
    let healthy = |i: usize| features.faults.get(i).is_some_and(|f| f.is_none());
    for (i, ch) in channels.iter().enumerate().take(features.channels) {
        let Some((_, x)) = place(ch).filter(|p| p.0 == flank) else {
            continue;
        };
        // Places, not channels: two pores at one place show no travel between them.
        let seen = channels
            .iter()
            .take(i)
            .any(|o| place(o).is_some_and(|p| p == (flank, x)));
        out.flank_channels += usize::from(!seen);
        if !healthy(i) || n >= order.len() {
            continue;
        }
        let mut p = n;
        while let Some(&prev) = p.checked_sub(1).and_then(|q| order.get(q)) {
            if prev.1 <= x {
                break;
            }
            if let Some(slot) = order.get_mut(p) {
                *slot = prev;
            }
            p -= 1;
        }
        if let Some(slot) = order.get_mut(p) {
            *slot = (i, x);
        }
        n += 1;
    }
    let level = |i: usize, h: usize| {
        let z = features.phasors.get(i).and_then(|p| p.get(h)).copied();
        let s = channels.get(i).map_or(1.0, |c| c.scale);
        z.map_or(0.0, |z| modulus(z) / s)
    };
    let share = |i: usize| {
        let a = features.phasors.get(i).map_or([0.0; 2], |p| p[0]);
        coherence(a, features.stds.get(i).copied().unwrap_or(0.0))
    };
    out.lead_coherence = share(features.lead);
    let mut best = [0.0f32; 2];
    for &(i, _) in order.get(..n).unwrap_or(&[]) {
        let c = share(i);
        if c > best[0] {
            best = [c, best[0]];
        } else if c > best[1] {
            best[1] = c;
        }
    }
    out.second_coherence = best[1];
    for w in order.get(..n).unwrap_or(&[]).windows(2) {
        let (&[(fore, x0), (aft, x1)], Some(slot)) = (w, out.pair.get_mut(out.pairs)) else {
            continue;
        };
        if x1 <= x0 {
            continue;
        }
        let (Some(&[a0, _]), Some(&[a1, _])) =
            (features.phasors.get(fore), features.phasors.get(aft))
        else {
            continue;
        };
        *slot = Pair {
            dx: x1 - x0,
            lag: unit_cross(a0, a1),
            level: level(fore, 0).min(level(aft, 0)),
            coherence: share(fore).min(share(aft)),
        };
        out.pairs += 1;
    }
    out
}

/// The thresholds of the no-wake rule; [`SHIPPED`] is the classifier's, other values are for
/// the study that chose it (sim-study `studies/array_reject.rs`, validation seeds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TravelRule {
    /// The band of passing frequencies (U/c) a wake's fundamental lies in.
    pub fundamental: [f32; 2],
    /// The lowest fundamental (U/c) taken below the band, and only when the lead channel
    /// holds at least [`Self::low_coherence`] of its variance in it: an orbiting 2P wake's
    /// slow modulation can be the lead's lowest strong line, and it travels along the body
    /// as the street does; noise puts its lowest line anywhere below the band but holds
    /// little of the variance in it, and a drift's line lies below this edge.
    pub low_fundamental: f32,
    /// Least [`Travel::lead_coherence`] of a fundamental between [`Self::low_fundamental`]
    /// and the band.
    pub low_coherence: f32,
    /// Below this lag (rad) on every pair the flank moves in phase: common mode.
    pub common_lag: f32,
    /// The lag per unit of chord (rad per c) of a wake's fundamental, `2 pi / lambda`.
    pub wavenumber: f32,
    /// Least mean over the pairs of `cos(lag - wavenumber dx)`: below it the lags are not
    /// those of a wave of the street's length.
    pub travel: f32,
    /// Least [`Travel::second_coherence`] over [`Travel::lead_coherence`]: below it no other
    /// channel of the flank hears the lead's line (a lone live sensor).
    pub coherence_ratio: f32,
}

/// The classifier's rule (chosen on validation inputs; docs/results.md, "Array classifier",
/// "No-wake inputs").
pub const SHIPPED: TravelRule = TravelRule {
    fundamental: [0.4, 2.0],
    low_fundamental: 0.04,
    low_coherence: 0.05,
    common_lag: 0.4,
    wavenumber: 2.0 * core::f32::consts::PI,
    travel: -0.5,
    coherence_ratio: 0.1,
};

/// `cos` of the angle between unit `z` and `e^{i theta}`.
fn cos_off(z: Phasor, theta: f32) -> f32 {
    let tau = 2.0 * core::f32::consts::PI;
    let (s, c) = sin_cos(theta - tau * libm::roundf(theta / tau));
    z[0] * c + z[1] * s
}

impl TravelRule {
    /// `true` for a window that is no wake: its fundamental outside the band (below it, unless
    /// it is above [`Self::low_fundamental`] and the lead holds [`Self::low_coherence`] of its
    /// variance in it); the lead's flank
    /// has two velocity channels in the list but not two healthy ones (nothing to check the
    /// travel on); the flank moves in phase; its lags are not a wave of the street's length;
    /// or no second channel hears the lead's line. A list without two velocity channels on
    /// the lead's flank is told by the band alone.
    pub fn rejects(&self, channels: &[ArrayChannel], features: &ArrayFeatures) -> bool {
        let f0 = features.fundamental;
        let [lo, hi] = self.fundamental;
        if !(f0.is_finite() && self.low_fundamental.min(lo) <= f0 && f0 <= hi) {
            return true;
        }
        let t = travel(channels, features);
        // NaN-safe: a comparison that is not true rejects.
        let loud_line = t.lead_coherence >= self.low_coherence;
        if f0 < lo && !loud_line {
            return true;
        }
        if t.pairs == 0 {
            return t.flank_channels >= 2;
        }
        let pairs = t.pair.get(..t.pairs).unwrap_or(&[]);
        let (_, cos_common) = sin_cos(self.common_lag.clamp(0.0, core::f32::consts::PI));
        if pairs.iter().all(|p| p.lag[0] > cos_common) {
            return true;
        }
        let mut sum = 0.0f32;
        for p in pairs {
            sum += cos_off(p.lag, self.wavenumber * p.dx);
        }
        if sum < self.travel * pairs.len() as f32 {
            return true;
        }
        // NaN-safe: a comparison that is not true rejects.
        let heard = t.second_coherence >= self.coherence_ratio * t.lead_coherence;
        !heard
    }
}

/// [`SHIPPED`]`.rejects(channels, features)`: the rule `decide` applies.
pub fn is_no_wake(channels: &[ArrayChannel], features: &ArrayFeatures) -> bool {
    SHIPPED.rejects(channels, features)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ARRAY_MAX_FEATURES;

    fn channel(name: &str) -> ArrayChannel {
        ArrayChannel {
            name: heapless::String::try_from(name).unwrap(),
            velocity: name.starts_with("u:"),
            scale: 0.5,
        }
    }

    /// Three velocity pores on the lower flank (listed out of order), one on the upper, a
    /// canal; the lower pores hear `amp[i] e^{-i k x_i}` at `f0`, each of variance `std^2`.
    fn window(f0: f32, k: f32, amp: [f32; 3]) -> (Vec<ArrayChannel>, ArrayFeatures) {
        let names = [
            "u:0.8:lower",
            "u:0.2:lower",
            "u:0.5:upper",
            "p:0.2:0.5:lower",
            "u:0.5:lower",
        ];
        let channels: Vec<ArrayChannel> = names.iter().map(|n| channel(n)).collect();
        let mut f = ArrayFeatures {
            values: [0.0; ARRAY_MAX_FEATURES],
            valid: [false; ARRAY_MAX_FEATURES],
            dim: 0,
            lead: 4,
            faults: [None; ARRAY_MAX_CHANNELS],
            channels: names.len(),
            fundamental: f0,
            side: None,
            phasors: [[[0.0; 2]; 2]; ARRAY_MAX_CHANNELS],
            stds: [1.0; ARRAY_MAX_CHANNELS],
        };
        for (slot, (x, a)) in [
            (0usize, (0.8f32, amp[2])),
            (1, (0.2, amp[0])),
            (4, (0.5, amp[1])),
        ] {
            let phase = -k * x;
            f.phasors[slot][0] = [a * libm::cosf(phase), a * libm::sinf(phase)];
        }
        f.phasors[2][0] = [0.3, 0.0];
        (channels, f)
    }

    /// Oracle: a wave of the street's length travelling aft is a wake; the same line in phase
    /// on every pore (a vibration), a line outside the band, a lone live pore, lags of a wave
    /// travelling forward, or a flank whose other pores are dead are not.
    #[test]
    fn only_a_wave_of_the_street_travelling_aft_passes() {
        let tau = 2.0 * core::f32::consts::PI;
        let (ch, f) = window(1.0, tau, [1.0, 1.2, 0.8]);
        let t = travel(&ch, &f);
        assert_eq!((t.pairs, t.flank_channels), (2, 3));
        assert!((t.pair[0].dx - 0.3).abs() < 1e-6 && (t.pair[1].dx - 0.3).abs() < 1e-6);
        // lag = A_fore conj(A_aft): e^{i k dx}.
        assert!((t.pair[0].lag[0] - libm::cosf(0.3 * tau)).abs() < 1e-5);
        assert!((t.pair[0].lag[1] - libm::sinf(0.3 * tau)).abs() < 1e-5);
        assert!((t.lead_coherence - 0.72).abs() < 1e-5 && (t.second_coherence - 0.5).abs() < 1e-5);
        assert!(!SHIPPED.rejects(&ch, &f));
        // A street a fifth longer or shorter still passes.
        assert!(!SHIPPED.rejects(&ch, &window(1.0, tau / 1.2, [1.0; 3]).1));
        assert!(!SHIPPED.rejects(&ch, &window(1.0, tau * 1.2, [1.0; 3]).1));
        // In phase: common mode.
        assert!(SHIPPED.rejects(&ch, &window(1.0, 0.0, [1.0, 1.2, 0.8]).1));
        // Travelling forward.
        assert!(SHIPPED.rejects(&ch, &window(1.0, -tau, [1.0; 3]).1));
        // Out of the band: a drift's line, a tone too high.
        assert!(SHIPPED.rejects(&ch, &window(0.03, tau, [1.0; 3]).1));
        assert!(SHIPPED.rejects(&ch, &window(2.5, tau, [1.0; 3]).1));
        // Below the band but above the drift's edge: a wake's slow line when the lead holds
        // a twentieth of its variance in it (here 0.72), noise's lowest line when it does not.
        assert!(!SHIPPED.rejects(&ch, &window(0.2, tau, [1.0, 1.2, 0.8]).1));
        assert!(SHIPPED.rejects(&ch, &window(0.2, tau, [0.2, 0.3, 0.2]).1));
        assert!(!SHIPPED.rejects(&ch, &window(0.4, tau, [0.2, 0.3, 0.2]).1));
        // One live: the others hear a hundredth of the line's share.
        assert!(SHIPPED.rejects(&ch, &window(1.0, tau, [0.08, 1.0, 0.08]).1));
        // The other two lower pores dead: nothing to check the travel on.
        let (ch, mut f) = window(1.0, tau, [1.0; 3]);
        f.faults[0] = Some(crate::array::Fault::Dead);
        assert!(!SHIPPED.rejects(&ch, &f), "one pair left");
        f.faults[1] = Some(crate::array::Fault::Dead);
        assert!(SHIPPED.rejects(&ch, &f));
        // A list with one velocity pore per flank is told by the band alone.
        let single = vec![channel("u:0.5:lower"), channel("u:0.5:upper")];
        let (_, mut f) = window(1.0, 0.0, [1.0; 3]);
        f.lead = 0;
        f.channels = 2;
        assert!(!SHIPPED.rejects(&single, &f));
    }

    #[test]
    fn places_parse_from_velocity_names() {
        assert_eq!(parse_unsigned("0.25"), Some(0.25));
        assert_eq!(parse_unsigned("1"), Some(1.0));
        assert_eq!(parse_unsigned(".5"), Some(0.5));
        assert_eq!(parse_unsigned("-0.5"), None);
        assert_eq!(parse_unsigned(""), None);
        assert_eq!(parse_unsigned("0.2e1"), None);
    }
}
