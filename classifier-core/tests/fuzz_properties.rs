//! The properties of the cargo-fuzz targets in `fuzz/fuzz_targets/` (which need a nightly
//! toolchain) as proptests on stable, so `cargo test` checks them on every run with a short
//! budget:
//!
//! - `library_decode`: any payload framed with a valid preamble and CRC either fails to decode
//!   or gives a table whose accessors are infallible (finite features, labels, prefixes) and
//!   that classifies without panicking.
//! - `classify_window`: any window (raw f32 bit patterns, and the same folded to moderate finite
//!   values) against both embedded libraries: non-finite samples are an error, an `Ok` has a
//!   finite distance, a valid entry index and a label consistent with the vote.
//! - `window_stream`: `Window` under random pushes (gaps, restarts, hostile sequence numbers,
//!   NaN/Inf) agrees with a reference model after every operation.

use std::collections::VecDeque;
use std::sync::OnceLock;

use classifier_core::config::{K_MAX, WINDOW_LEN};
use classifier_core::features::FeatureError;
use classifier_core::library::{FORMAT_VERSION, MAGIC, PREAMBLE_LEN, Table};
use classifier_core::spectrum::SpectrumError;
use classifier_core::window::{Window, WindowError, WindowStats};
use classifier_core::{ClassifyError, classify_window, default_library};
use proptest::prelude::*;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

fn frame(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(PREAMBLE_LEN + payload.len() + 4);
    out.extend_from_slice(&MAGIC);
    out.push(FORMAT_VERSION);
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = CRC.checksum(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn libraries() -> &'static [Table<'static>; 2] {
    static LIBS: OnceLock<[Table<'static>; 2]> = OnceLock::new();
    LIBS.get_or_init(|| {
        [
            default_library::paper().expect("embedded paper library decodes"),
            default_library::enhanced().expect("embedded enhanced library decodes"),
        ]
    })
}

fn check_table(table: &Table<'_>) {
    let dim = table.dim();
    assert_eq!(dim, table.feature_set().dim());
    assert!((1..=K_MAX).contains(&table.default_k()));
    for i in 0..table.len().min(256) {
        let (fv, label) = table.entry(i).expect("entry in range");
        assert_eq!(table.label(i), Some(label));
        assert_eq!(fv.as_slice().len(), dim);
        for j in 0..dim {
            let x = table.feature(i, j).expect("feature in range");
            assert!(x.is_finite());
        }
    }
    assert!(table.entry(table.len()).is_none());
    assert!(table.feature(0, dim).is_none());
    let prefix = table.prefix(table.len() / 2);
    assert_eq!(prefix.len(), table.len() / 2);
    let w: [f32; WINDOW_LEN] = core::array::from_fn(|n| (n as f32 * 0.05).sin());
    let _ = classify_window(table, &w, 0);
}

/// A window from 32-bit patterns: NaN, infinities, denormals and huge values all occur.
fn raw_window(bits: &[u32]) -> Box<[f32; WINDOW_LEN]> {
    let mut w = Box::new([0.0f32; WINDOW_LEN]);
    for (x, &b) in w.iter_mut().zip(bits.iter().cycle()) {
        *x = f32::from_bits(b);
    }
    w
}

fn check_classification(window: &[f32; WINDOW_LEN], tamed: bool) {
    let finite = window.iter().all(|x| x.is_finite());
    for table in libraries() {
        for k in [0, 1, K_MAX] {
            match classify_window(table, window, k) {
                Ok(c) => {
                    assert!(finite, "a window with non-finite samples classified");
                    assert!(c.nearest_distance.is_finite() && c.nearest_distance >= 0.0);
                    assert!((c.nearest_index as usize) < table.len());
                    assert_eq!(c.label.vote_class(), c.class);
                    assert_eq!(c.votes, c.counts[c.class as usize]);
                    let k_used = if k == 0 { table.default_k() } else { k };
                    assert_eq!(c.k as usize, k_used.min(table.len()));
                    let f = c.extraction.features.as_slice();
                    assert_eq!(f.len(), table.dim());
                    assert!(f.iter().all(|x| x.is_finite()), "features {f:?}");
                }
                Err(ClassifyError::Features(FeatureError::Spectrum(
                    SpectrumError::NonFinite { index },
                ))) => {
                    assert!(index < WINDOW_LEN);
                    assert!(!tamed, "NonFinite at {index} for a tamed window");
                }
                Err(ClassifyError::Features(FeatureError::Fit(_))) => {}
                Err(e) => panic!("unexpected error for a valid table and k: {e:?}"),
            }
        }
    }
}

/// What `Window<N>` should do, written the obvious way.
struct Model<const N: usize> {
    next_seq: Option<u64>,
    good: VecDeque<f32>,
    stats: WindowStats,
}

impl<const N: usize> Model<N> {
    fn push(&mut self, seq: u64, x: f32) -> Result<(), WindowError> {
        let mut event = None;
        if let Some(expected) = self.next_seq
            && seq != expected
        {
            self.stats.gaps = self.stats.gaps.saturating_add(1);
            if seq > expected {
                self.stats.lost = self.stats.lost.saturating_add(seq - expected);
            }
            self.good.clear();
            event = Some(WindowError::Gap { expected, got: seq });
        }
        self.next_seq = Some(seq.wrapping_add(1));
        if !x.is_finite() {
            self.stats.non_finite += 1;
            self.good.clear();
            return Err(event.unwrap_or(WindowError::NonFinite { seq }));
        }
        self.good.push_back(x);
        if self.good.len() > N {
            self.good.pop_front();
        }
        self.stats.accepted += 1;
        event.map_or(Ok(()), Err)
    }
}

/// One operation of the stream: how to pick the sequence number, and the sample.
#[derive(Debug, Clone)]
enum Op {
    /// Push at the expected sequence number plus `delta` (0: no gap).
    Push { delta: i16, sample: f32 },
    /// Push at an absolute sequence number (restarts, hostile values near u64::MAX).
    PushAt { seq: u64, sample: f32 },
    /// Forget everything.
    Reset,
}

fn sample() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => (-128i32..128).prop_map(|v| v as f32),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => any::<u32>().prop_map(f32::from_bits),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        40 => sample().prop_map(|sample| Op::Push { delta: 0, sample }),
        4 => (any::<i16>(), sample()).prop_map(|(delta, sample)| Op::Push { delta, sample }),
        2 => (
            prop_oneof![any::<u64>(), (u64::MAX - 64..=u64::MAX)],
            sample()
        )
            .prop_map(|(seq, sample)| Op::PushAt { seq, sample }),
        1 => Just(Op::Reset),
    ]
}

fn run_stream<const N: usize>(ops: &[Op]) {
    let mut w = Box::new(Window::<N>::new());
    let mut m = Model::<N> {
        next_seq: None,
        good: VecDeque::new(),
        stats: WindowStats::default(),
    };
    let mut out = Box::new([0.0f32; N]);
    for op in ops {
        let expected = m.next_seq.unwrap_or(0);
        let (seq, x) = match *op {
            Op::Push { delta, sample } => (expected.wrapping_add(delta as i64 as u64), sample),
            Op::PushAt { seq, sample } => (seq, sample),
            Op::Reset => {
                w.reset();
                m = Model {
                    next_seq: None,
                    good: VecDeque::new(),
                    stats: WindowStats::default(),
                };
                continue;
            }
        };
        assert_eq!(w.push(seq, x), m.push(seq, x), "push({seq}, {x:?})");
        assert_eq!(w.valid_len(), m.good.len());
        assert_eq!(w.is_ready(), m.good.len() == N);
        assert_eq!(w.last_seq(), m.next_seq.map(|s| s.wrapping_sub(1)));
        assert_eq!(w.stats(), m.stats);
        match w.copy_latest(&mut out) {
            Ok(newest) => {
                assert_eq!(Some(newest), w.last_seq());
                assert!(out.iter().eq(m.good.iter()));
            }
            Err(nr) => assert_eq!((nr.valid, nr.needed), (m.good.len(), N)),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn framed_payloads_decode_into_valid_tables_or_fail(
        payload in proptest::collection::vec(any::<u8>(), 0..400),
    ) {
        if let Ok(table) = Table::decode(&frame(&payload)) {
            check_table(&table);
        }
    }

    #[test]
    fn mutated_default_libraries_decode_into_valid_tables_or_fail(
        enhanced in any::<bool>(),
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..4),
    ) {
        // The embedded library's payload, mutated behind a valid frame: reaches the checks the
        // CRC would otherwise hide.
        let bytes = if enhanced { default_library::ENHANCED } else { default_library::PAPER };
        let mut payload = bytes[PREAMBLE_LEN..bytes.len() - 4].to_vec();
        for (at, value) in flips {
            let i = at.index(payload.len());
            payload[i] = value;
        }
        if let Ok(table) = Table::decode(&frame(&payload)) {
            check_table(&table);
        }
    }

    #[test]
    fn any_window_classifies_or_fails_cleanly(
        bits in proptest::collection::vec(any::<u32>(), 1..64),
        period in 2usize..512,
    ) {
        let raw = raw_window(&bits);
        check_classification(&raw, false);
        // Folded into moderate finite values with a repeating period, so the spectrum, the
        // fit and the kNN are reached.
        let mut tame = Box::new([0.0f32; WINDOW_LEN]);
        for (i, t) in tame.iter_mut().enumerate() {
            let x = raw[i % period];
            *t = if x.is_finite() { x % 1.0e3 } else { 0.0 };
        }
        check_classification(&tame, true);
    }

    #[test]
    fn window_streams_agree_with_the_model(ops in proptest::collection::vec(op(), 0..400)) {
        run_stream::<16>(&ops);
        run_stream::<WINDOW_LEN>(&ops);
    }
}
