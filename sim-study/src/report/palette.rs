//! One colour per regime, used by every figure (colour-blind-safe Okabe-Ito hues).

use classifier_core::WakeLabel;
use plotters::style::RGBColor;

/// The colour of a regime in every figure.
pub const fn regime_colour(label: WakeLabel) -> RGBColor {
    match label {
        WakeLabel::Vk => RGBColor(0, 114, 178),   // blue
        WakeLabel::Rvk => RGBColor(86, 180, 233), // sky blue: the other 2S street
        WakeLabel::E1 => RGBColor(0, 158, 115),   // bluish green
        WakeLabel::O1 => RGBColor(213, 94, 0),    // vermilion
        WakeLabel::O2 => RGBColor(204, 121, 167), // reddish purple
    }
}

/// 2P initial conditions outside the three library regimes ("other", separatrices).
pub const OTHER: RGBColor = RGBColor(150, 150, 150);
/// Fitted curves, test points and highlights.
pub const HIGHLIGHT: RGBColor = RGBColor(230, 0, 0);
/// Level curves of H.
pub const CONTOUR: RGBColor = RGBColor(170, 170, 170);
/// Separatrices.
pub const SEPARATRIX: RGBColor = RGBColor(0, 0, 0);
