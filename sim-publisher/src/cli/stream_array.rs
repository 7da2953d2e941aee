//! The wakes of `sim-publisher stream --envelope array [--channels LIST|lateral-line]`: draws
//! of the array envelope (conventions §10: either side, yaw, h in [0.1, 1] L, a 10-40 dB noise
//! floor), each simulated for every channel of the list and sent as interleaved frames with its
//! truth (regime, side, h, yaw, strength).
//!
//! Wake j's draw depends only on the stream's seed: a ChaCha8 stream gives each wake the seed
//! of one array-envelope draw set and the label to take from it.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use classifier_core::config::{DT, WINDOW_LEN};
use pipeline::cli::BadArgument;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim_physics::array::envelope::{ArrayDraw, array_draws, simulate_draw};
use sim_physics::array::geometry::WakeSide as SimSide;
use sim_physics::array::{ArrayModel, ChannelList, Geometry};
use sim_physics::signal::SensorConfig;
use sim_physics::wake::WakeSpec;

use crate::publish_array::ArrayTruth;

/// Draws and simulates array wakes in a fixed order for one seed.
pub struct ArrayWakeSource {
    config: SensorConfig,
    list: ChannelList,
    reference: Vec<f64>,
    rng: ChaCha8Rng,
    noise_free: bool,
}

/// One simulated array wake: interleaved frames and what is true about it.
pub struct ArrayWake {
    /// `WINDOW_LEN` frames of every channel, interleaved.
    pub frames: Vec<f32>,
    /// Regime, side, h, yaw, strength.
    pub truth: ArrayTruth,
    /// One line for the log.
    pub description: String,
}

/// `--channels` (default: the lateral line), checked before anything is opened.
pub fn channel_list(text: Option<&str>) -> anyhow::Result<ChannelList> {
    let list = ChannelList::parse(text.unwrap_or(sim_physics::array::channel::LATERAL_LINE_NAME))
        .map_err(|e| BadArgument(format!("--channels: {e}")))?;
    pipeline::ArrayLayout::new(0, &list.names)
        .map_err(|e| BadArgument(format!("--channels: {e}")))?;
    ArrayModel::new(&SensorConfig::default(), Geometry::paper(), &list)
        .map_err(|e| BadArgument(format!("--channels: {e}")))?;
    Ok(list)
}

impl ArrayWakeSource {
    /// The source of `list` for `seed`; `noise_free` drops the envelope's noise floor.
    pub fn new(list: ChannelList, seed: u64, noise_free: bool) -> anyhow::Result<Self> {
        let config = SensorConfig::default();
        anyhow::ensure!(
            config.samples == WINDOW_LEN,
            "the simulator's window is {} samples, the classifier's {WINDOW_LEN}",
            config.samples
        );
        let reference = ArrayModel::new(&config, Geometry::paper(), &list)
            .and_then(|m| m.reference_std())
            .context("the channels' reference wake")?;
        Ok(Self {
            config,
            list,
            reference,
            rng: ChaCha8Rng::seed_from_u64(seed),
            noise_free,
        })
    }

    /// The next wake.
    pub fn next_wake(&mut self) -> anyhow::Result<ArrayWake> {
        let draws = array_draws(1, self.rng.random(), self.config.strip_period);
        let mut draw: ArrayDraw = draws[self.rng.random_range(0..draws.len())];
        if self.noise_free {
            draw.draw.noise = None;
        }
        let r = simulate_draw(&self.config, &self.list, &draw, &self.reference)
            .with_context(|| format!("simulating {:?}", draw.draw.spec))?;
        let c = r.channels.len();
        let mut frames = vec![0.0f32; WINDOW_LEN * c];
        for (ch, samples) in r.channels.iter().enumerate() {
            for (i, &v) in samples.iter().take(WINDOW_LEN).enumerate() {
                frames[i * c + ch] = v as f32;
            }
        }
        let strength = match r.spec {
            WakeSpec::TwoS { gamma_abs, .. } => gamma_abs,
            WakeSpec::TwoP { strength_s, .. } => strength_s,
        };
        let side = match r.geometry.side {
            SimSide::Below => classifier_core::array::WakeSide::Below,
            SimSide::Above => classifier_core::array::WakeSide::Above,
        };
        let truth = ArrayTruth {
            label: r.label.to_u8(),
            side: side as u8,
            h: r.h_over_l as f32,
            yaw: r.geometry.yaw_deg as f32,
            strength: strength as f32,
        };
        let description = format!(
            "side={} h={:.3} yaw={:.1} strength={strength:.3} snr={}",
            side.name(),
            r.h_over_l,
            r.geometry.yaw_deg,
            r.noise
                .map_or("clean".to_string(), |n| format!("{:.1} dB", n.snr_db))
        );
        Ok(ArrayWake {
            frames,
            truth,
            description,
        })
    }
}

/// Writes one wake as `sim-publisher signal --channels` CSV (`t,<names>`, the exact f32 values
/// sent) to `DIR/wake-NNNNNN.csv`, for `classifier file --array`.
pub fn write_array_csv(
    dir: &Path,
    wake_id: u64,
    names: &[String],
    frames: &[f32],
) -> anyhow::Result<()> {
    let path = dir.join(format!("wake-{wake_id:06}.csv"));
    let file = pipeline::output::AtomicFile::claim("--dump-dir", &path)?;
    let mut out = pipeline::output::buffered(&file)?;
    writeln!(out, "t,{}", names.join(","))?;
    let c = names.len().max(1);
    for (i, frame) in frames.chunks(c).enumerate() {
        write!(out, "{:.2}", i as f64 * f64::from(DT))?;
        for v in frame {
            write!(out, ",{v}")?;
        }
        writeln!(out)?;
    }
    pipeline::output::finish(out)?;
    file.commit()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
