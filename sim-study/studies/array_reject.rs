//! The array's no-wake rule (classifier-core `array/reject.rs`) on validation inputs only:
//! array-envelope wakes of the validation seed and array non-wakes of their own validation
//! seed. Prints, per input, what the rule reads (one CSV line each) so its thresholds can be
//! chosen, then what the shipped rule rejects.
//! `cargo run --release -p sim-study --example array_reject -- WAKES_PER_REGIME NON_WAKES_PER_KIND [second]`
//! (`second`: the second validation set, which confirms thresholds chosen on the first).

use classifier_core::array::default::lateral_line;
use classifier_core::array::reject::{SHIPPED, travel};
use classifier_core::array::{ArrayFeatures, HostArrayScratch, array_features, decide};
use sim_physics::array::ChannelList;
use sim_physics::signal::SensorConfig;
use sim_study::array::build::sure;
use sim_study::array::nonwake::array_non_wakes;
use sim_study::array::probe::sizes_from_args;
use sim_study::array::seeds;
use sim_study::array::wakes::{features, simulate};
use sim_study::progress::Progress;

fn line(tag: &str, f: &ArrayFeatures, answered: bool, extra: &str) -> String {
    let channels = lateral_line_channels();
    let t = travel(&channels, f);
    let mut s = format!(
        "{tag},{extra},{answered},{},{:.4},{},{},{:.3e},{:.3e}",
        SHIPPED.rejects(&channels, f),
        f.fundamental,
        t.pairs,
        t.flank_channels,
        t.lead_coherence,
        t.second_coherence
    );
    let wrap = |a: f32| {
        let tau = std::f32::consts::TAU;
        a - tau * (a / tau).round()
    };
    for p in t.pair.iter().take(2) {
        s += &format!(
            ",{:.4},{:.4},{:.3e},{:.3e}",
            p.dx,
            wrap(p.lag[1].atan2(p.lag[0])),
            p.level,
            p.coherence
        );
    }
    s
}

/// Whether the library's own rule (confidence or votes, distance) answers: what the no-wake rule adds to.
fn library_answers(table: &classifier_core::array::ArrayTable<'_>, f: ArrayFeatures) -> bool {
    sure(table.header(), table, &decide(table, f))
}

fn lateral_line_channels() -> Vec<classifier_core::array::ArrayChannel> {
    lateral_line()
        .map(|t| t.header().channels.to_vec())
        .unwrap_or_default()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (per, nper) = sizes_from_args((100, 100));
    let table = lateral_line()?;
    let channels = table.header().channels.to_vec();
    let second = std::env::args().any(|a| a == "second");
    let (wake_seed, non_wake_seed) = if second {
        (seeds::VALIDATION_SECOND, seeds::NON_WAKE_VALIDATION_SECOND)
    } else {
        (seeds::VALIDATION, seeds::NON_WAKE_VALIDATION)
    };
    let wakes = simulate(
        &SensorConfig::default(),
        &ChannelList::lateral_line(),
        per,
        wake_seed,
        &Progress::shown(false),
    )?;
    println!(
        "kind,label,snr,h,yaw,answered,rejected,f0,pairs,flank,lc,sc,dx0,lag0,l0,c0,dx1,lag1,l1,c1"
    );
    for (w, f) in wakes.iter().zip(features(&channels, &wakes)) {
        let Ok(f) = f else { continue };
        let a = library_answers(&table, f);
        let extra = format!(
            "{},{:.1},{:.3},{:.1}",
            w.target.label.name(),
            w.snr_db,
            w.target.h,
            w.target.yaw_deg
        );
        println!("{}", line("wake", &f, a, &extra));
    }
    let mut scratch = HostArrayScratch::new();
    for n in array_non_wakes(&channels, nper, non_wake_seed, SensorConfig::default().dt) {
        let Ok(f) = array_features(&channels, &n.windows, &mut scratch) else {
            println!("{},-,0,0,0,false,true,0,0,0,0,0", n.kind.name());
            continue;
        };
        let a = library_answers(&table, f);
        println!("{}", line(n.kind.name(), &f, a, "-,0,0,0"));
    }
    Ok(())
}
