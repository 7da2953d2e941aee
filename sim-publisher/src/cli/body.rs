//! `sim-publisher body [--panels P] [--alpha DEG]`: CSV `x,y,side,u_surface` of every collocation
//! point, with the fluid-side tangential speed in the freestream alone.

use super::limits;
use sim_physics::body::PanelBody;
use std::io::Write;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Panel count, even, 4..=1000.
    #[arg(long, default_value_t = 40, value_parser = pipeline::cli::range::int_in(limits::PANELS.0, limits::PANELS.1))]
    panels: usize,
    /// Angle of attack in degrees, [-90, 90].
    #[arg(long, default_value_t = 0.0, value_parser = pipeline::cli::range::f64_in(limits::ALPHA_DEG.0, limits::ALPHA_DEG.1))]
    alpha: f64,
    /// Thickness ratio, [10^-6, 0.999] (0.20 for NACA 0020).
    #[arg(long, default_value_t = 0.20, value_parser = pipeline::cli::range::f64_in(limits::THICKNESS.0, limits::THICKNESS.1))]
    thickness: f64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    limits::even_panels(args.panels)?;
    let body = PanelBody::naca(args.thickness, args.panels)?;
    let speed = body.freestream_surface_speed(args.alpha.to_radians());
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(out, "x,y,side,u_surface")?;
    for (p, u) in body.geometry().panels.iter().zip(&speed) {
        writeln!(
            out,
            "{},{},{},{u}",
            p.collocation.re,
            p.collocation.im,
            p.side.name()
        )?;
    }
    out.flush()?;
    Ok(())
}
