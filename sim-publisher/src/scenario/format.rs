//! The scenario file (docs/scenarios.md): TOML, read bounded, checked whole before anything is
//! simulated or published, so a bad file costs one line and exit 2.

use std::path::Path;

use classifier_core::WakeLabel;
use classifier_core::config::DT;
use pipeline::BATCH_CAPACITY;
use pipeline::cli::BadArgument;
use serde::Deserialize;
use sim_physics::wake::pair::IMPULSE_SET;
use sim_physics::wake::{StreetKind, WakeSpec};

use crate::cli::limits;

/// Largest scenario file, bytes: a timeline is a few lines per segment.
pub const MAX_SCENARIO_BYTES: u64 = 256 << 10;
/// Most segments in one timeline.
pub const MAX_SEGMENTS: usize = 1000;
/// Most plays of the timeline (`repeat`).
pub const MAX_REPEAT: u32 = 10_000;
/// Longest segment, time units (10^5 samples: 400 KB of f32, a few seconds of simulation).
pub const MAX_SEGMENT_DURATION: f64 = 1000.0;

/// What one segment plays.
#[derive(Debug, Clone, PartialEq)]
pub enum SegmentWake {
    /// A wake with given parameters (2P: `warmup` before the segment starts).
    Fixed { spec: WakeSpec, warmup: f64 },
    /// A wake of this label drawn from the field envelope (conventions §8) at each play; `None`:
    /// a uniformly random label.
    Field(Option<WakeLabel>),
    /// No wake: the sensor sees only its noise.
    None,
}

/// One segment of a timeline, in samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub wake: SegmentWake,
    /// Samples of the segment: a whole number of batches, so a batch never holds two segments.
    pub samples: usize,
    /// Samples at the start of the segment over which the previous one fades out (0: abrupt).
    pub fade: usize,
    /// Closest-vortex distance h / L (`None`: 0.2, or the field draw's).
    pub h_over_l: Option<f64>,
    /// Sensor SNR, dB (`None`: the scenario's, or the field draw's).
    pub snr_db: Option<f64>,
}

/// A checked timeline.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub segments: Vec<Segment>,
    /// Plays of the whole timeline (field draws are redrawn each time).
    pub repeat: u32,
    /// Seed of the field draws and the noise (`--seed` overrides).
    pub seed: u64,
    /// Sensor SNR, dB, of segments that set none (`None`: noise-free).
    pub snr_db: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileText {
    seed: Option<u64>,
    repeat: Option<u32>,
    snr_db: Option<f64>,
    name: Option<String>,
    description: Option<String>,
    segment: Vec<SegmentText>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentText {
    wake: String,
    duration: f64,
    fade: Option<f64>,
    gamma: Option<f64>,
    phase: Option<f64>,
    p: Option<f64>,
    x0: Option<f64>,
    y0: Option<f64>,
    s: Option<f64>,
    warmup: Option<f64>,
    label: Option<String>,
    h: Option<f64>,
    snr_db: Option<f64>,
}

fn bad(message: String) -> BadArgument {
    BadArgument(message)
}

/// Reads and checks a scenario file; every refusal is a [`BadArgument`] naming the file.
pub fn load(path: &Path) -> anyhow::Result<Scenario> {
    let shown = path.display();
    let text = pipeline::input::read_bounded_text(path, MAX_SCENARIO_BYTES, "scenario file")
        .map_err(|e| {
            // A missing or unreadable file is the caller's to fix too: exit 2, with the cause.
            let cause = std::error::Error::source(&e).map_or(String::new(), |c| format!(": {c}"));
            bad(format!("--scenario {shown}: {e}{cause}"))
        })?;
    parse(&text).map_err(|e| bad(format!("--scenario {shown}: {}", e.0)).into())
}

/// Parses and checks scenario text.
pub fn parse(text: &str) -> Result<Scenario, BadArgument> {
    let file: FileText = toml::from_str(text).map_err(|e| bad(one_line(&e.to_string())))?;
    let _ = (file.name, file.description);
    if file.segment.is_empty() || file.segment.len() > MAX_SEGMENTS {
        return Err(bad(format!(
            "a scenario has 1..={MAX_SEGMENTS} [[segment]] tables, this one {}",
            file.segment.len()
        )));
    }
    let repeat = file.repeat.unwrap_or(1);
    pipeline::cli::require((1..=MAX_REPEAT).contains(&repeat), || {
        format!("repeat = {repeat}: expected 1..={MAX_REPEAT}")
    })?;
    if let Some(snr) = file.snr_db {
        check_snr(snr, "snr_db")?;
    }
    let segments = file
        .segment
        .iter()
        .enumerate()
        .map(|(i, s)| segment(s).map_err(|e| bad(format!("segment {}: {}", i + 1, e.0))))
        .collect::<Result<Vec<_>, _>>()?;
    if segments[0].fade > 0 && repeat == 1 {
        return Err(bad(
            "segment 1: fade needs a segment before it (repeat > 1 fades from the last)".into(),
        ));
    }
    Ok(Scenario {
        segments,
        repeat,
        seed: file.seed.unwrap_or(0),
        snr_db: file.snr_db,
    })
}

/// TOML errors span several lines (the offending line, a caret): keep their first line and
/// the position.
fn one_line(message: &str) -> String {
    let mut lines = message.lines().map(str::trim).filter(|l| !l.is_empty());
    let first = lines.next().unwrap_or("invalid TOML");
    match lines.next_back() {
        Some(last) if last != first && !last.starts_with('|') && !last.starts_with('^') => {
            format!("{first}: {last}")
        }
        _ => first.to_string(),
    }
}

fn check_in(value: f64, (lo, hi): (f64, f64), name: &str) -> Result<f64, BadArgument> {
    pipeline::cli::require(value.is_finite() && (lo..=hi).contains(&value), || {
        format!("{name} = {value}: expected [{lo}, {hi}]")
    })?;
    Ok(value)
}

fn check_snr(snr: f64, name: &str) -> Result<f64, BadArgument> {
    check_in(snr, limits::SNR_DB, name)
}

/// Samples of a duration: whole batches, at least one.
fn batches_of(duration: f64) -> usize {
    let per_batch = BATCH_CAPACITY as f64 * f64::from(DT);
    ((duration / per_batch).round() as usize).max(1) * BATCH_CAPACITY
}

fn segment(s: &SegmentText) -> Result<Segment, BadArgument> {
    let duration = s.duration;
    pipeline::cli::require(
        duration.is_finite() && duration > 0.0 && duration <= MAX_SEGMENT_DURATION,
        || format!("duration = {duration}: expected (0, {MAX_SEGMENT_DURATION}] time units"),
    )?;
    let samples = batches_of(duration);
    let fade = match s.fade {
        None => 0,
        Some(f) => {
            check_in(f, (0.0, duration), "fade")?;
            ((f / f64::from(DT)).round() as usize).min(samples)
        }
    };
    let wake = wake_of(s)?;
    let h_over_l =
        s.h.map(|h| check_in(h, limits::H_OVER_L, "h"))
            .transpose()?;
    let snr_db = s.snr_db.map(|v| check_snr(v, "snr_db")).transpose()?;
    if wake == SegmentWake::None && (h_over_l.is_some() || snr_db.is_some()) {
        return Err(bad(
            "wake = \"none\" takes no h or snr_db (its noise is the previous wake's)".into(),
        ));
    }
    Ok(Segment {
        wake,
        samples,
        fade,
        h_over_l,
        snr_db,
    })
}

/// The keys each wake kind takes; any other parameter key is refused.
fn allowed(s: &SegmentText, kind: &str, keys: &[&str]) -> Result<(), BadArgument> {
    let given = [
        ("gamma", s.gamma.is_some()),
        ("phase", s.phase.is_some()),
        ("p", s.p.is_some()),
        ("x0", s.x0.is_some()),
        ("y0", s.y0.is_some()),
        ("s", s.s.is_some()),
        ("warmup", s.warmup.is_some()),
        ("label", s.label.is_some()),
    ];
    match given.iter().find(|(k, set)| *set && !keys.contains(k)) {
        Some((key, _)) => Err(bad(format!("wake = \"{kind}\" takes no {key}"))),
        None => Ok(()),
    }
}

fn need(v: Option<f64>, kind: &str, key: &str) -> Result<f64, BadArgument> {
    v.ok_or_else(|| bad(format!("wake = \"{kind}\" needs {key}")))
}

fn wake_of(s: &SegmentText) -> Result<SegmentWake, BadArgument> {
    let kind = s.wake.to_ascii_lowercase();
    match kind.as_str() {
        "vk" | "rvk" => {
            allowed(s, &kind, &["gamma", "phase"])?;
            let street = if kind == "vk" {
                StreetKind::Vk
            } else {
                StreetKind::Rvk
            };
            let gamma = need(s.gamma, &kind, "gamma")?;
            check_in(gamma, (f64::MIN_POSITIVE, limits::GAMMA_ABS_MAX), "gamma")?;
            let phase = check_in(s.phase.unwrap_or(0.0), limits::PHASE, "phase")?;
            Ok(SegmentWake::Fixed {
                spec: WakeSpec::two_s(street, gamma, phase),
                warmup: 0.0,
            })
        }
        "2p" => {
            allowed(s, &kind, &["p", "x0", "y0", "s", "warmup"])?;
            let p = need(s.p, &kind, "p")?;
            pipeline::cli::require(sim_physics::wake::pair::impulse_in_set(p), || {
                format!("p = {p}: expected one of {IMPULSE_SET:?}")
            })?;
            let x0 = check_in(need(s.x0, &kind, "x0")?, limits::X0, "x0")?;
            let y0 = check_in(need(s.y0, &kind, "y0")?, limits::Y0, "y0")?;
            let strength = need(s.s, &kind, "s")?;
            check_in(strength, (f64::MIN_POSITIVE, limits::STRENGTH_S_MAX), "s")?;
            let warmup = check_in(s.warmup.unwrap_or(0.0), limits::WARMUP, "warmup")?;
            Ok(SegmentWake::Fixed {
                spec: WakeSpec::two_p(p, x0, y0, strength),
                warmup,
            })
        }
        "field" => {
            allowed(s, &kind, &["label"])?;
            let label = match s.label.as_deref() {
                None | Some("any") => None,
                Some(name) => Some(WakeLabel::parse(name).ok_or_else(|| {
                    bad(format!(
                        "label = \"{name}\": expected vK, rvK, E1, O1, O2 or any"
                    ))
                })?),
            };
            Ok(SegmentWake::Field(label))
        }
        "none" => {
            allowed(s, &kind, &[])?;
            Ok(SegmentWake::None)
        }
        other => Err(bad(format!(
            "wake = \"{other}\": expected vk, rvk, 2p, field or none"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = r#"
        seed = 3
        [[segment]]
        wake = "vk"
        gamma = 0.4
        duration = 81.92
        [[segment]]
        wake = "2p"
        p = -0.803
        x0 = 1.2
        y0 = -1.0
        s = 0.8
        duration = 40.96
        fade = 5.0
    "#;

    #[test]
    fn durations_become_whole_batches() {
        let s = parse(TWO).unwrap();
        assert_eq!(s.segments[0].samples, 8192);
        assert_eq!(s.segments[1].samples, 4096);
        assert_eq!(s.segments[1].fade, 500);
        assert_eq!(s.seed, 3);
        assert_eq!(s.repeat, 1);
        // 1 time unit = 100 samples, rounded to 2 batches of 64.
        assert_eq!(batches_of(1.0), 128);
        assert_eq!(batches_of(0.001), 64);
    }

    #[test]
    fn bad_files_are_one_line_refusals() {
        let cases = [
            ("", "segment"),
            ("[[segment]]\nwake = \"vk\"\nduration = 10", "needs gamma"),
            (
                "[[segment]]\nwake = \"vk\"\ngamma = 0.4\nduration = -1",
                "duration",
            ),
            (
                "[[segment]]\nwake = \"2p\"\np = -0.3\nx0 = 0\ny0 = 1\ns = 1\nduration = 10",
                "one of",
            ),
            (
                "[[segment]]\nwake = \"fish\"\nduration = 10",
                "expected vk, rvk",
            ),
            (
                "[[segment]]\nwake = \"none\"\nduration = 10\nfade = 1",
                "fade needs",
            ),
            (
                "[[segment]]\nwake = \"none\"\nduration = 10\ngamma = 1",
                "takes no gamma",
            ),
            (
                "[[segment]]\nwake = \"none\"\nduration = 10\ncolour = 1",
                "colour",
            ),
            (
                "[[segment]]\nwake = \"none\"\nduration = inf",
                "duration = inf",
            ),
            (
                "repeat = 0\n[[segment]]\nwake = \"none\"\nduration = 10",
                "repeat",
            ),
            ("[[segment]\n", ""),
        ];
        for (text, wanted) in cases {
            let err = parse(text).expect_err(text).0;
            assert!(!err.contains('\n'), "{text:?}: {err:?}");
            assert!(err.contains(wanted), "{text:?}: {err:?}");
        }
    }

    #[test]
    fn field_segments_take_a_label_or_any() {
        let text = "[[segment]]\nwake = \"field\"\nlabel = \"O2\"\nduration = 50\n\
                    [[segment]]\nwake = \"field\"\nduration = 50";
        let s = parse(text).unwrap();
        assert_eq!(s.segments[0].wake, SegmentWake::Field(Some(WakeLabel::O2)));
        assert_eq!(s.segments[1].wake, SegmentWake::Field(None));
    }
}
