//! Progress of long work: one handle passed down instead of a `bool` in every signature.
//!
//! Bars go to stderr and only stderr (stdout carries the tables). The bars of one handle share
//! one [`MultiProgress`], so a stage's bar and the bars of the work inside it each keep their
//! own line. indicatif hides them when stderr is not a terminal, and [`Progress::HIDDEN`] hides
//! them everywhere (`--quiet`, tests).

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// Where long work draws its progress bars, if anywhere.
#[derive(Clone, Debug, Default)]
pub struct Progress {
    bars: Option<MultiProgress>,
}

impl Progress {
    /// No bars (`--quiet`, tests).
    pub const HIDDEN: Progress = Progress { bars: None };

    /// Bars on stderr when `show`, else [`Progress::HIDDEN`].
    pub fn shown(show: bool) -> Self {
        if show {
            Progress {
                bars: Some(MultiProgress::new()),
            }
        } else {
            Progress::HIDDEN
        }
    }

    /// A bar of `len` steps named `message`.
    pub fn bar(&self, len: usize, message: &str) -> ProgressBar {
        let Some(bars) = &self.bars else {
            return ProgressBar::hidden();
        };
        let pb = bars.add(ProgressBar::new(len as u64));
        pb.set_style(
            ProgressStyle::with_template("{msg:>24} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        pb.set_message(message.to_string());
        pb
    }

    /// A bar over the `len` stages of a long command: its message names the stage under way
    /// (`set_message`), the bars of the work inside the stage appear below it.
    pub fn stages(&self, len: usize, message: &str) -> ProgressBar {
        let Some(bars) = &self.bars else {
            return ProgressBar::hidden();
        };
        let pb = bars.add(ProgressBar::new(len as u64));
        pb.set_style(
            ProgressStyle::with_template("stage {pos}/{len} {msg} ({elapsed})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        pb.set_message(message.to_string());
        pb.enable_steady_tick(std::time::Duration::from_millis(500));
        pb
    }
}
