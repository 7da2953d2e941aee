//! Loss accounting on sequence-numbered streams that may restart.

/// Counts lost messages in a sequence-numbered stream that may restart.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct GapCounter {
    expected: Option<(u64, u64)>,
    /// Units (samples or results) known to be lost.
    pub lost: u64,
    /// Times the source restarted (new id).
    pub restarts: u64,
}

/// What [`GapCounter::observe`] found about one message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Continuity {
    /// The message follows the previous one.
    InOrder,
    /// `n` units are missing before this message.
    Gap(u64),
    /// The source restarted (new id) or went backwards: start afresh.
    Restarted,
}

impl GapCounter {
    /// Records a message from source `id` covering sequence numbers `[first, first + len)`.
    pub fn observe(&mut self, id: u64, first: u64, len: u64) -> Continuity {
        let outcome = match self.expected {
            None => Continuity::InOrder,
            Some((expected_id, _)) if expected_id != id => {
                self.restarts = self.restarts.saturating_add(1);
                Continuity::Restarted
            }
            Some((_, next)) if first == next => Continuity::InOrder,
            Some((_, next)) if first > next => {
                let missing = first - next;
                self.lost = self.lost.saturating_add(missing);
                Continuity::Gap(missing)
            }
            Some(_) => {
                self.restarts = self.restarts.saturating_add(1);
                Continuity::Restarted
            }
        };
        // Sequence numbers come from another process's shared memory: a hostile or corrupt `first`
        // near u64::MAX must not overflow.
        self.expected = Some((id, first.saturating_add(len)));
        outcome
    }
}

/// Counts windows that never produced a result, from the window indices of the results of one
/// stream (see [`crate::messages::ClassificationResult::window_index`]).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct WindowCounter {
    /// `(stream_id, window_index)` of the newest result.
    last: Option<(u64, u64)>,
    /// Windows without a result between results of one stream.
    pub lost: u64,
}

impl WindowCounter {
    /// Records a result for window `index` of stream `stream_id`; returns the windows skipped
    /// since the previous result of that stream. A new stream starts afresh (its first result
    /// sets the baseline); an index at or below the newest one (a duplicate) counts nothing.
    pub fn observe(&mut self, stream_id: u64, index: u64) -> u64 {
        let missing = match self.last {
            Some((stream, last)) if stream == stream_id => {
                if index <= last {
                    return 0;
                }
                index - last - 1
            }
            _ => 0,
        };
        self.lost = self.lost.saturating_add(missing);
        self.last = Some((stream_id, index));
        missing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_counter_counts_skipped_indices_within_a_stream() {
        let mut w = WindowCounter::default();
        assert_eq!(w.observe(1, 5), 0);
        assert_eq!(w.observe(1, 6), 0);
        assert_eq!(w.observe(1, 10), 3);
        // A duplicate or an older window changes nothing.
        assert_eq!(w.observe(1, 8), 0);
        assert_eq!(w.observe(1, 11), 0);
        // A new stream starts afresh, wherever its indices begin.
        assert_eq!(w.observe(2, 0), 0);
        assert_eq!(w.observe(2, 2), 1);
        assert_eq!(w.lost, 4);
        // Hostile indices saturate.
        assert_eq!(w.observe(2, u64::MAX), u64::MAX - 3);
        assert_eq!(w.lost, u64::MAX);
    }

    #[test]
    fn gap_counter_tells_gaps_from_restarts() {
        let mut gaps = GapCounter::default();
        assert_eq!(gaps.observe(7, 0, 64), Continuity::InOrder);
        assert_eq!(gaps.observe(7, 64, 64), Continuity::InOrder);
        assert_eq!(gaps.observe(7, 256, 64), Continuity::Gap(128));
        assert_eq!(gaps.observe(8, 0, 64), Continuity::Restarted);
        assert_eq!(gaps.observe(8, 0, 64), Continuity::Restarted);
        assert_eq!((gaps.lost, gaps.restarts), (128, 2));
    }

    #[test]
    fn gap_counter_saturates_on_hostile_sequence_numbers() {
        let mut gaps = GapCounter::default();
        assert_eq!(gaps.observe(1, u64::MAX - 10, 64), Continuity::InOrder);
        // The expected next number saturated at u64::MAX instead of wrapping to 53.
        assert_eq!(gaps.observe(1, u64::MAX, 64), Continuity::InOrder);
        assert_eq!(gaps.observe(1, 0, 64), Continuity::Restarted);
        assert_eq!(
            gaps.observe(1, u64::MAX, u64::MAX),
            Continuity::Gap(u64::MAX - 64)
        );
        gaps.lost = u64::MAX - 1;
        gaps.observe(1, 0, 1);
        assert_eq!(gaps.observe(1, u64::MAX, 1), Continuity::Gap(u64::MAX - 1));
        assert_eq!(gaps.lost, u64::MAX);
    }
}
