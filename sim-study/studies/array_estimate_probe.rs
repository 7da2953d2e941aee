//! Dumps what the array estimates could be made from, on validation wakes only: per wake
//! (seed `array::seeds::VALIDATION`) its truth, the committed library's vote and neighbour
//! estimates, and its features; then the library's entries (features and truth). One CSV
//! line each, for fitting estimate models offline.
//! `cargo run --release -p sim-study --example array_estimate_probe -- PER_REGIME > dump.csv`

use classifier_core::array::default::lateral_line;
use classifier_core::array::{WakeSide, decide};
use sim_study::array::build::sure;
use sim_study::array::probe::validation_wakes;
use sim_study::array::wakes::features;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let per = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100);
    let table = lateral_line()?;
    let h = table.header();
    let channels = h.channels.to_vec();
    eprintln!(
        "committed library: log half widths (h, strength) {:?}",
        h.log_half_width
    );
    let wakes = validation_wakes(per)?;
    let side = |s: WakeSide| u8::from(s == WakeSide::Above);
    for (w, f) in wakes.iter().zip(features(&channels, &wakes)) {
        let Ok(f) = f else { continue };
        let r = decide(&table, f);
        let answered = sure(h, &table, &r);
        let t = w.target;
        let mut line = format!(
            "q,{},{},{},{},{},{},{:.2},{},{},{},{},{},{},{},{}",
            t.label as u8,
            side(t.side),
            t.h,
            t.yaw_deg,
            t.strength,
            u8::from(answered),
            w.snr_db,
            r.voted as u8,
            r.votes,
            r.h.value,
            r.strength.value,
            r.h.lo,
            r.h.hi,
            r.strength.lo,
            r.strength.hi
        );
        for (x, v) in f.as_slice().iter().zip(&f.valid) {
            line += &if *v { format!(",{x}") } else { ",nan".into() };
        }
        println!("{line}");
    }
    for i in 0..table.len() {
        let Some(t) = table.target(i) else { continue };
        let mut line = format!(
            "e,{},{},{},{},{},1,0,0,0,0,0,0,0,0,0",
            t.label as u8,
            side(t.side),
            t.h,
            t.yaw_deg,
            t.strength
        );
        for j in 0..h.dim() {
            line += &format!(",{}", table.feature(i, j));
        }
        println!("{line}");
    }
    Ok(())
}
