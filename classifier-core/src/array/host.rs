//! The host's form of an array window: full-rate channels given whole (`windows[c]`: one
//! [`WINDOW_LEN`]-sample window of channel c) are fed through an [`ArrayWindow`] kept in a
//! [`HostArrayScratch`], reset per call, so a batch of windows reuses one window instead of
//! allocating one each. The same bits as the streaming form, which feeds the window frame by
//! frame.

use super::classify::{ArrayClassification, decide};
use super::features::{ArrayFeatureError, ArrayFeatures, ArrayScratch, window_features};
use super::header::ArrayChannel;
use super::table::ArrayTable;
use super::window::ArrayWindow;
use crate::config::{ARRAY_MAX_CHANNELS, WINDOW_LEN};

/// The window full-rate channels are fed through and the features' scratch: about 34 KiB,
/// on the heap ([`HostArrayScratch::new`]), one per thread.
#[derive(Clone, Debug, Default)]
pub struct HostArrayScratch {
    window: ArrayWindow,
    scratch: ArrayScratch,
}

impl HostArrayScratch {
    /// Zeroed scratch on the heap.
    pub fn new() -> Box<Self> {
        Box::default()
    }

    /// Feeds `windows` (channel by channel, `channels`' order) into the window, emptied first.
    fn feed(
        &mut self,
        channels: &[ArrayChannel],
        windows: &[[f32; WINDOW_LEN]],
    ) -> Result<(), ArrayFeatureError> {
        let c = channels.len();
        let mismatch = ArrayFeatureError::ChannelCount {
            expected: c,
            got: windows.len(),
        };
        if windows.len() != c || c == 0 || c > ARRAY_MAX_CHANNELS {
            return Err(mismatch);
        }
        self.window
            .reset(c)
            .and_then(|()| self.window.extend_channels(windows))
            .map_err(|_| mismatch)
    }
}

/// The features of `windows` (one full-rate window per channel of `channels`, same order):
/// the host's form of [`window_features`], with the same bits.
pub fn array_features(
    channels: &[ArrayChannel],
    windows: &[[f32; WINDOW_LEN]],
    scratch: &mut HostArrayScratch,
) -> Result<ArrayFeatures, ArrayFeatureError> {
    scratch.feed(channels, windows)?;
    window_features(channels, &scratch.window, &mut scratch.scratch)
}

/// Classifies one window given as full-rate channels (`windows[c]`: channel c of the
/// table's list): the host's form of [`super::classify_array_window`], with the same bits.
pub fn classify_array(
    table: &ArrayTable<'_>,
    windows: &[[f32; WINDOW_LEN]],
    scratch: &mut HostArrayScratch,
) -> Result<ArrayClassification, ArrayFeatureError> {
    let features = array_features(&table.header().channels, windows, scratch)?;
    Ok(decide(table, features))
}
