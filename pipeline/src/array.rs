//! The messages of a lateral line (many channels) on the live pipeline: [`ArrayBatch`] on
//! `NS/array` (frames of every channel), [`ArrayLayout`] on `NS/layout` (which channels, once
//! per stream) and [`ArrayEstimate`] on `NS/wake` (where the wake is, beside each window's
//! [`crate::ClassificationResult`] on `NS/results`).
//!
//! The channel list is announced once per stream: the publisher sends one [`ArrayLayout`] with
//! its `stream_id` before the first batch, and the layout service keeps it as history, so a
//! consumer that joins later still receives it. Every batch names its layout by
//! [`ArrayBatch::layout_id`] (a hash of the channel names): a consumer compares it with the
//! layout it knows for that stream and refuses a batch whose list it cannot use, in one line.
//!
//! Sequence numbers count frames (one sample of every channel), with the single-sensor stream's
//! rules (see [`crate::messages`]): windows aligned to them hold one wake, `stream_id` changes
//! when the publisher restarts.

use classifier_core::config::{ARRAY_CHANNEL_NAME_LEN, ARRAY_MAX_CHANNELS, WINDOW_LEN};
use iceoryx2::prelude::*;

use crate::messages::NO_LABEL;

/// Frames in one [`ArrayBatch`]: as many as a single-sensor batch has samples, so both streams
/// close windows at the same sequence numbers (10 channels: 2.5 KiB of samples per message).
pub const ARRAY_BATCH_FRAMES: usize = crate::messages::BATCH_CAPACITY;
const _: () = assert!(WINDOW_LEN.is_multiple_of(ARRAY_BATCH_FRAMES));

/// `truth_side` / `side` byte meaning "not known".
pub const NO_SIDE: u8 = u8::MAX;

/// One batch of consecutive frames of a lateral line, interleaved: sample `i` of channel `c`
/// is `samples[i * channels + c]`, channels in the order of the stream's [`ArrayLayout`].
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("lateral_line::ArrayBatch")]
pub struct ArrayBatch {
    /// Sequence number of the first frame (frames since the publisher started).
    pub first_seq: u64,
    /// Random per publisher run; changes when a publisher restarts.
    pub stream_id: u64,
    /// Monotonic ns when the batch was handed to iceoryx2.
    pub sent_ns: u64,
    /// Index of the wake these frames belong to (0, 1, 2, ... per publisher run).
    pub wake_id: u64,
    /// [`layout_id`] of the channel list (the stream's [`ArrayLayout`]).
    pub layout_id: u64,
    /// Simulation time of the first frame, convective units.
    pub t0: f64,
    /// Sampling interval, convective units.
    pub dt: f32,
    /// Valid frames (1..=[`ARRAY_BATCH_FRAMES`]).
    pub count: u32,
    /// Channels per frame (1..=[`ARRAY_MAX_CHANNELS`]).
    pub channels: u32,
    /// True closest-vortex distance h / L (NaN: not known).
    pub truth_h: f32,
    /// True yaw of the wake, degrees (NaN: not known).
    pub truth_yaw: f32,
    /// True strength: `|Gamma|` of a 2S street, `S` of a 2P wake (NaN: not known).
    pub truth_strength: f32,
    /// True regime ([`classifier_core::WakeLabel`] byte, or [`NO_LABEL`]).
    pub truth: u8,
    /// True side ([`classifier_core::array::WakeSide`] byte, or [`NO_SIDE`]).
    pub truth_side: u8,
    /// Reserved, zero.
    pub reserved: [u8; 6],
    /// The frames; only the first `count * channels` values are meaningful.
    pub samples: [f32; ARRAY_BATCH_FRAMES * ARRAY_MAX_CHANNELS],
}

impl ArrayBatch {
    /// An empty batch (no frames).
    pub const fn empty() -> Self {
        Self {
            first_seq: 0,
            stream_id: 0,
            sent_ns: 0,
            wake_id: 0,
            layout_id: 0,
            t0: 0.0,
            dt: 0.0,
            count: 0,
            channels: 0,
            truth_h: f32::NAN,
            truth_yaw: f32::NAN,
            truth_strength: f32::NAN,
            truth: NO_LABEL,
            truth_side: NO_SIDE,
            reserved: [0; 6],
            samples: [0.0; ARRAY_BATCH_FRAMES * ARRAY_MAX_CHANNELS],
        }
    }

    /// Channels per frame, bounded by the capacity (the value comes from another process).
    pub fn channel_count(&self) -> usize {
        (self.channels as usize).min(ARRAY_MAX_CHANNELS)
    }

    /// Valid frames, bounded so that they fit the buffer.
    pub fn frame_count(&self) -> usize {
        let channels = self.channel_count().max(1);
        (self.count as usize).min(self.samples.len() / channels)
    }

    /// The valid frames, interleaved.
    pub fn frames(&self) -> &[f32] {
        &self.samples[..self.frame_count() * self.channel_count()]
    }
}

impl Default for ArrayBatch {
    fn default() -> Self {
        Self::empty()
    }
}

/// The channel list of one stream, announced once (see the module docs).
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("lateral_line::ArrayLayout")]
pub struct ArrayLayout {
    /// The stream it describes.
    pub stream_id: u64,
    /// [`layout_id`] of the names.
    pub layout_id: u64,
    /// Channels (1..=[`ARRAY_MAX_CHANNELS`]).
    pub channels: u32,
    /// Reserved, zero.
    pub reserved: [u8; 4],
    /// The channel names (`u:0.5:lower`, `p:0.2:0.5:upper`, conventions §10), zero-padded.
    pub names: [[u8; ARRAY_CHANNEL_NAME_LEN]; ARRAY_MAX_CHANNELS],
}

/// Why a channel list cannot be announced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LayoutError {
    /// No channel, or more than [`ARRAY_MAX_CHANNELS`].
    Count(usize),
    /// A name longer than [`ARRAY_CHANNEL_NAME_LEN`] bytes, or empty.
    Name(String),
}

impl core::fmt::Display for LayoutError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LayoutError::Count(n) => write!(
                f,
                "{n} channels; a stream carries 1 to {ARRAY_MAX_CHANNELS}"
            ),
            LayoutError::Name(name) => write!(
                f,
                "channel name {name:?} is empty or longer than {ARRAY_CHANNEL_NAME_LEN} bytes"
            ),
        }
    }
}

impl std::error::Error for LayoutError {}

/// The id of a channel list: FNV-1a over the names, each followed by a comma. Two lists with
/// the same names in the same order have the same id.
pub fn layout_id<S: AsRef<str>>(names: &[S]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for name in names {
        for &b in name.as_ref().as_bytes().iter().chain(b",") {
            hash ^= u64::from(b);
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
    }
    hash
}

impl ArrayLayout {
    /// The layout of `names` for stream `stream_id`.
    pub fn new<S: AsRef<str>>(stream_id: u64, names: &[S]) -> Result<Self, LayoutError> {
        if names.is_empty() || names.len() > ARRAY_MAX_CHANNELS {
            return Err(LayoutError::Count(names.len()));
        }
        let mut layout = Self::empty();
        for (slot, name) in layout.names.iter_mut().zip(names) {
            let bytes = name.as_ref().as_bytes();
            if bytes.is_empty() || bytes.len() > ARRAY_CHANNEL_NAME_LEN {
                return Err(LayoutError::Name(name.as_ref().to_string()));
            }
            slot[..bytes.len()].copy_from_slice(bytes);
        }
        layout.stream_id = stream_id;
        layout.layout_id = layout_id(names);
        layout.channels = names.len() as u32;
        Ok(layout)
    }

    /// No channels.
    pub const fn empty() -> Self {
        Self {
            stream_id: 0,
            layout_id: 0,
            channels: 0,
            reserved: [0; 4],
            names: [[0; ARRAY_CHANNEL_NAME_LEN]; ARRAY_MAX_CHANNELS],
        }
    }

    /// The names (bytes that are not UTF-8 are replaced).
    pub fn names(&self) -> Vec<String> {
        self.names
            .iter()
            .take((self.channels as usize).min(ARRAY_MAX_CHANNELS))
            .map(|n| {
                let end = n.iter().position(|&b| b == 0).unwrap_or(n.len());
                String::from_utf8_lossy(&n[..end]).into_owned()
            })
            .collect()
    }

    /// Whether the id matches the names (a layout from another process is checked once).
    pub fn is_consistent(&self) -> bool {
        let names = self.names();
        !names.is_empty() && layout_id(&names) == self.layout_id
    }
}

impl Default for ArrayLayout {
    fn default() -> Self {
        Self::empty()
    }
}

/// An estimate with its nominal 90% interval.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lateral_line::Interval")]
pub struct Interval {
    /// The estimate.
    pub value: f32,
    /// Lower end.
    pub lo: f32,
    /// Upper end.
    pub hi: f32,
}

impl Interval {
    /// No estimate (NaN everywhere).
    pub const NONE: Self = Self {
        value: f32::NAN,
        lo: f32::NAN,
        hi: f32::NAN,
    };
}

/// `faults` byte of a healthy channel.
pub const FAULT_NONE: u8 = 0;
/// `faults` byte of a dead channel (no signal).
pub const FAULT_DEAD: u8 = 1;
/// `faults` byte of a stuck channel (non-finite samples).
pub const FAULT_STUCK: u8 = 2;
/// `faults` byte of a saturated channel.
pub const FAULT_SATURATED: u8 = 3;

/// Where the wake of one array window is (`NS/wake`), published just before the window's
/// [`crate::ClassificationResult`], which has the same `node_id` and `result_seq`.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("lateral_line::ArrayEstimate")]
pub struct ArrayEstimate {
    /// `result_seq` of the window's result.
    pub result_seq: u64,
    /// `node_id` of the classifier.
    pub node_id: u64,
    /// `stream_id` of the frames.
    pub stream_id: u64,
    /// Last frame of the window.
    pub window_last_seq: u64,
    /// Distance to the nearest library entry (NaN: not classified).
    pub distance: f32,
    /// How sure the classifier is of `voted`: the regime model's probability (a library
    /// without a model: the share of the neighbours that voted it); NaN: not classified.
    pub confidence: f32,
    /// Closest-vortex distance h / L.
    pub h: Interval,
    /// Yaw, degrees.
    pub yaw: Interval,
    /// `|Gamma|` (2S) or `S` (2P).
    pub strength: Interval,
    /// True h / L (NaN: not known).
    pub truth_h: f32,
    /// True yaw, degrees (NaN: not known).
    pub truth_yaw: f32,
    /// True strength (NaN: not known).
    pub truth_strength: f32,
    /// Estimated side ([`classifier_core::array::WakeSide`] byte, [`NO_SIDE`]: none).
    pub side: u8,
    /// True side ([`NO_SIDE`]: not known).
    pub truth_side: u8,
    /// The label the model (or the vote) chose, answered or not ([`NO_LABEL`]: not classified).
    pub voted: u8,
    /// Neighbours that voted it.
    pub votes: u8,
    /// Neighbours consulted.
    pub k: u8,
    /// Channels of the window.
    pub channels: u8,
    /// Index of the channel the regime features were read from ([`u8::MAX`]: none).
    pub lead: u8,
    /// Reserved, zero.
    pub reserved: u8,
    /// Per channel (stream order): `FAULT_*`.
    pub faults: [u8; ARRAY_MAX_CHANNELS],
    /// Reserved, zero.
    pub reserved2: [u8; 2],
}

impl ArrayEstimate {
    /// Nothing estimated.
    pub const fn empty() -> Self {
        Self {
            result_seq: 0,
            node_id: 0,
            stream_id: 0,
            window_last_seq: 0,
            distance: f32::NAN,
            confidence: f32::NAN,
            h: Interval::NONE,
            yaw: Interval::NONE,
            strength: Interval::NONE,
            truth_h: f32::NAN,
            truth_yaw: f32::NAN,
            truth_strength: f32::NAN,
            side: NO_SIDE,
            truth_side: NO_SIDE,
            voted: NO_LABEL,
            votes: 0,
            k: 0,
            channels: 0,
            lead: u8::MAX,
            reserved: 0,
            faults: [FAULT_NONE; ARRAY_MAX_CHANNELS],
            reserved2: [0; 2],
        }
    }

    /// Whether the window was classified (the estimates are meaningful).
    pub fn is_estimated(&self) -> bool {
        self.voted != NO_LABEL && self.h.value.is_finite()
    }
}

impl Default for ArrayEstimate {
    fn default() -> Self {
        Self::empty()
    }
}

/// `below`, `above` or `-`.
pub fn side_name(byte: u8) -> &'static str {
    classifier_core::array::WakeSide::from_u8(byte).map_or("-", |s| s.name())
}

/// `dead`, `stuck`, `saturated`, or `None` for a healthy channel.
pub fn fault_name(byte: u8) -> Option<&'static str> {
    match byte {
        FAULT_DEAD => Some("dead"),
        FAULT_STUCK => Some("stuck"),
        FAULT_SATURATED => Some("saturated"),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_layout_round_trips_its_names_and_ids_them_by_order() {
        let names = ["u:0.2:lower", "p:0.2:0.5:upper"];
        let layout = ArrayLayout::new(7, &names).unwrap();
        assert_eq!(layout.names(), names);
        assert!(layout.is_consistent());
        assert_ne!(
            layout_id(&names),
            layout_id(&["p:0.2:0.5:upper", "u:0.2:lower"])
        );
        // The separator keeps "a,bc" and "ab,c" apart.
        assert_ne!(layout_id(&["a", "bc"]), layout_id(&["ab", "c"]));
        let mut forged = layout;
        forged.names[0][0] = b'p';
        assert!(!forged.is_consistent());
    }

    #[test]
    fn a_layout_refuses_what_a_message_cannot_hold() {
        assert_eq!(
            ArrayLayout::new::<&str>(0, &[]).unwrap_err(),
            LayoutError::Count(0)
        );
        let eleven = ["u:0.5:lower"; 11];
        assert_eq!(
            ArrayLayout::new(0, &eleven).unwrap_err(),
            LayoutError::Count(11)
        );
        let long = "u:0.5000000000000000000000:lower";
        assert!(matches!(
            ArrayLayout::new(0, &[long]),
            Err(LayoutError::Name(_))
        ));
    }

    #[test]
    fn a_batch_from_another_process_is_read_within_its_buffer() {
        let mut batch = ArrayBatch::empty();
        batch.channels = 99;
        batch.count = u32::MAX;
        assert_eq!(batch.channel_count(), ARRAY_MAX_CHANNELS);
        assert_eq!(batch.frames().len(), batch.samples.len());
        batch.channels = 3;
        batch.count = 2;
        assert_eq!(batch.frames().len(), 6);
    }
}
