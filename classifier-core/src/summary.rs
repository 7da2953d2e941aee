//! The one-line text summary of a classified window, written to any [`core::fmt::Write`].
//!
//! `classifier file` on the host and the firmware on the microcontroller both print through
//! [`write_line`], so the same [`Classification`] bits give the same text on both: there is no
//! second formatter that could drift. Format:
//!
//! `FILE label=L votes=V/K dist=D mu=.. a=.. sigma=..`
//!
//! with `L` the answer: a wake label, or `unknown` when the nearest library entry is beyond the
//! library's rejection distance ([`write_no_fit_line`] for a window without a spectrum fit);
//! `V` the neighbours voting for the winning class, `K` the neighbours consulted, `D` the
//! distance to the nearest library entry in the library's scaled feature space (what the kNN
//! compares), and the Gaussian fit's `mu`, `a`, `sigma`. Numbers are printed by [`Shortest`]
//! (the text of Rust's `Display` for `f32` without core's float formatting, which would link
//! panic paths into the firmware).
//!
//! [`write_bits`] is the machine-readable twin: every value as the hex of its `f32` bits, for
//! comparisons that must be exact.
//!
//! [`write_array_line`] is the line of an array window, printed by `classifier file --array`
//! and the array firmware alike:
//!
//! `FILE label=L votes=V/K dist=D side=S h=H [LO,HI] yaw=Y [LO,HI] strength=G [LO,HI]`
//!
//! then ` faults=NAME:KIND,...` when channels were left out; `dist` with 4 decimals, `h` and
//! `strength` with 3, `yaw` (degrees) with 1 ([`Fixed`]: the text of `{:.N}`);
//! [`write_array_bits`] is its exact twin.

use core::fmt::{Display, Write};

use crate::array::{ArrayChannel, ArrayClassification, Estimate};
use crate::classify::Classification;
use crate::fixed::Fixed;
use crate::shortest::Shortest;

/// Writes the text summary of `c` for the window named `name` (no newline).
pub fn write_line<W: Write + ?Sized>(
    w: &mut W,
    name: &dyn Display,
    c: &Classification,
) -> core::fmt::Result {
    let fit = &c.extraction.fit;
    write!(
        w,
        "{name} label={} votes={}/{} dist={} mu={} a={} sigma={}",
        c.answer_name(),
        c.votes,
        c.k,
        Shortest(c.nearest_distance),
        Shortest(fit.mu),
        Shortest(fit.a),
        Shortest(fit.sigma)
    )
}

/// The line of a window whose spectrum has no Gaussian fit: no wake, answered `unknown`, with
/// `-` for the numbers it does not have.
pub fn write_no_fit_line<W: Write + ?Sized>(w: &mut W, name: &dyn Display) -> core::fmt::Result {
    write!(
        w,
        "{name} label={} votes=0/0 dist=- mu=- a=- sigma=-",
        crate::classify::UNKNOWN
    )
}

/// Writes `c` as `name label=L votes=V k=K nearest=I dist=.. mu=.. a=.. sigma=.. rms=.. sign=..
/// features=..,..` with every `f32` as 8 hex digits of its bits (no newline).
pub fn write_bits<W: Write + ?Sized>(
    w: &mut W,
    name: &dyn Display,
    c: &Classification,
) -> core::fmt::Result {
    let e = &c.extraction;
    write!(
        w,
        "{name} label={} votes={} k={} nearest={} dist={:08x} mu={:08x} a={:08x} sigma={:08x} \
         rms={:08x} sign={:08x} features=",
        c.label,
        c.votes,
        c.k,
        c.nearest_index,
        c.nearest_distance.to_bits(),
        e.fit.mu.to_bits(),
        e.fit.a.to_bits(),
        e.fit.sigma.to_bits(),
        e.fit.rms_residual.to_bits(),
        e.sign_statistic.to_bits(),
    )?;
    for (i, x) in e.features.as_slice().iter().enumerate() {
        if i > 0 {
            w.write_char(',')?;
        }
        write!(w, "{:08x}", x.to_bits())?;
    }
    Ok(())
}

/// Writes the line of the array window `c` named `name` (no newline); `channels` are the
/// library's, in its order (they name the faulty ones).
pub fn write_array_line<W: Write + ?Sized>(
    w: &mut W,
    name: &dyn Display,
    channels: &[ArrayChannel],
    c: &ArrayClassification,
) -> core::fmt::Result {
    let estimate = |w: &mut W, key: &str, e: Estimate, decimals: usize| {
        write!(
            w,
            " {key}={} [{},{}]",
            Fixed(e.value, decimals),
            Fixed(e.lo, decimals),
            Fixed(e.hi, decimals)
        )
    };
    write!(w, "{name} label=")?;
    w.write_str(c.answer_name())?;
    write!(
        w,
        " votes={}/{} dist={} side=",
        c.votes,
        c.k,
        Fixed(c.distance, 4)
    )?;
    w.write_str(c.side.name())?;
    estimate(w, "h", c.h, 3)?;
    estimate(w, "yaw", c.yaw, 1)?;
    estimate(w, "strength", c.strength, 3)?;
    let mut first = true;
    for (ch, fault) in channels.iter().zip(&c.features.faults) {
        let Some(fault) = fault else { continue };
        w.write_str(if first { " faults=" } else { "," })?;
        first = false;
        w.write_str(&ch.name)?;
        w.write_char(':')?;
        w.write_str(fault.name())?;
    }
    Ok(())
}

/// Writes the array window `c` as `name label=L voted=V votes=N k=K dist=.. side=S h=..,..,..
/// yaw=..,..,.. strength=..,..,.. lead=I fundamental=.. features=..,.. valid=0110..` with every
/// `f32` as 8 hex digits of its bits (estimates as value, lo, hi; the features `..dim`) (no
/// newline): [`write_array_line`]'s exact twin.
pub fn write_array_bits<W: Write + ?Sized>(
    w: &mut W,
    name: &dyn Display,
    c: &ArrayClassification,
) -> core::fmt::Result {
    write!(w, "{name} label=")?;
    w.write_str(c.answer_name())?;
    w.write_str(" voted=")?;
    w.write_str(c.voted.name())?;
    write!(
        w,
        " votes={} k={} dist={:08x} side=",
        c.votes,
        c.k,
        c.distance.to_bits()
    )?;
    w.write_str(c.side.name())?;
    for (key, e) in [("h", c.h), ("yaw", c.yaw), ("strength", c.strength)] {
        write!(
            w,
            " {key}={:08x},{:08x},{:08x}",
            e.value.to_bits(),
            e.lo.to_bits(),
            e.hi.to_bits()
        )?;
    }
    let f = &c.features;
    write!(
        w,
        " lead={} fundamental={:08x} features=",
        f.lead,
        f.fundamental.to_bits()
    )?;
    for (i, x) in f.as_slice().iter().enumerate() {
        if i > 0 {
            w.write_char(',')?;
        }
        write!(w, "{:08x}", x.to_bits())?;
    }
    w.write_str(" valid=")?;
    for &v in f.valid.iter().take(f.dim) {
        w.write_char(if v { '1' } else { '0' })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::{Extraction, FeatureSet, FeatureVector};
    use crate::fit::GaussianFit;
    use crate::label::{VoteClass, WakeLabel};

    fn classification() -> Classification {
        Classification {
            label: WakeLabel::Rvk,
            class: VoteClass::TwoS,
            votes: 4,
            k: 5,
            counts: [4, 1, 0, 0],
            nearest_distance: 0.125,
            nearest_index: 17,
            extraction: Extraction {
                features: FeatureVector::from_slice(FeatureSet::Paper, &[0.87, 0.1, 1.0e-7])
                    .unwrap(),
                fit: GaussianFit {
                    mu: 0.87,
                    a: 0.1,
                    sigma: 1.0e-7,
                    rms_residual: 2.0,
                    iterations: 3,
                },
                sign_statistic: -0.5,
                fundamental: 0.87,
                envelope_variation: 0.1,
                harmonics: Default::default(),
            },
            rejected: false,
        }
    }

    #[test]
    fn text_line_has_the_documented_fields() {
        let mut s = String::new();
        write_line(&mut s, &"w.csv", &classification()).unwrap();
        assert_eq!(
            s,
            "w.csv label=rvK votes=4/5 dist=0.125 mu=0.87 a=0.1 sigma=0.0000001"
        );
        // A rejected window keeps its numbers, its answer is unknown.
        let rejected = Classification {
            rejected: true,
            ..classification()
        };
        s.clear();
        write_line(&mut s, &"w.csv", &rejected).unwrap();
        assert_eq!(
            s,
            "w.csv label=unknown votes=4/5 dist=0.125 mu=0.87 a=0.1 sigma=0.0000001"
        );
        s.clear();
        write_no_fit_line(&mut s, &"n.csv").unwrap();
        assert_eq!(s, "n.csv label=unknown votes=0/0 dist=- mu=- a=- sigma=-");
    }

    #[test]
    fn bits_line_spells_every_f32_exactly() {
        let mut s = String::new();
        write_bits(&mut s, &"w", &classification()).unwrap();
        assert_eq!(
            s,
            "w label=rvK votes=4 k=5 nearest=17 dist=3e000000 mu=3f5eb852 a=3dcccccd \
             sigma=33d6bf95 rms=40000000 sign=bf000000 features=3f5eb852,3dcccccd,33d6bf95"
        );
    }
}
