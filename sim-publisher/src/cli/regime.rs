//! `sim-publisher regime --p P --x0 X --y0 Y [--gamma G] [--json]`: the 2P regime of an initial
//! separation, one of `E1`, `O1`, `O2`, `other`.

use pipeline::cli::require;

use super::limits;
use sim_physics::wake::pair::GAMMA_RATIO;
use sim_physics::wake::regime::RegimeClassifier;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Vertical impulse P, [-1, 1].
    #[arg(long = "p", value_parser = pipeline::cli::range::f64_in(limits::IMPULSE.0, limits::IMPULSE.1))]
    impulse_p: f64,
    /// Initial X, [-pi, pi].
    #[arg(long, value_parser = pipeline::cli::range::f64_in(limits::X0.0, limits::X0.1))]
    x0: f64,
    /// Initial Y, [-10, 10].
    #[arg(long, value_parser = pipeline::cli::range::f64_in(limits::Y0.0, limits::Y0.1))]
    y0: f64,
    /// Strength ratio gamma in (0, 1/2).
    #[arg(long, default_value_t = GAMMA_RATIO)]
    gamma: f64,
    /// Print a JSON object with H, windings and the relative period instead.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let gamma = args.gamma;
    require(gamma > 0.0 && gamma <= 0.5, || {
        format!("--gamma {gamma}: the strength ratio must be in (0, 1/2]")
    })?;
    require(gamma != 0.5, || {
        "--gamma 0.5: the (1,4) singular point is at infinity; the regimes need gamma < 1/2".into()
    })?;
    let classifier = RegimeClassifier::new(args.gamma, args.impulse_p)?;
    let c = classifier.classify(args.x0, args.y0);
    if args.json {
        let value = serde_json::json!({
            "regime": c.regime.name(),
            "h": c.h,
            "winding_axis": c.winding_axis,
            "winding_o2": c.winding_o2,
            "winding_o1": c.winding_o1,
            "centres_enclosed": c.centres_enclosed,
            "saddles_enclosed": c.saddles_enclosed,
            "period": c.period,
            "period_units": "L^2/S",
        });
        println!("{value}");
    } else {
        println!("{}", c.regime.name());
    }
    Ok(())
}
