//! The array classifier (`qemu.sh --array`): each embedded window of the lateral line takes the
//! path a sensor node would take: its frames (one sample per channel, in the library's channel
//! order) arrive in DMA-sized blocks, each handed to a static [`ArrayWindow`] where it lies
//! (`extend`, which decimates them on ingest), and the full window is classified with a static
//! [`ArrayScratch`] (`classify_array_window`). Those two statics are the path's RAM. Output: the
//! lines of `classifier file --array`, through `classifier_core::summary::write_array_line`.

use core::fmt::Write as _;
use core::ptr::addr_of_mut;

use classifier_core::array::{
    ArrayClassification, ArrayFeatureError, ArrayScratch, ArrayTable, ArrayWindow,
    ArrayWindowError, classify_array_window,
};
use classifier_core::config::WINDOW_LEN;
use classifier_core::summary::{write_array_bits, write_array_line};

use crate::output::{Line, Name};
use crate::{ARRAY_CHANNELS, INPUTS, MODE, Mode, dma_memory};

/// Frames per transfer of the stand-in ADC's DMA (a half buffer of one sample per channel).
pub const BLOCK: usize = 32;
const _: () = assert!(WINDOW_LEN.is_multiple_of(BLOCK));

static mut WINDOW: ArrayWindow = ArrayWindow::new();
static mut SCRATCH: ArrayScratch = ArrayScratch::new();

/// The statics of the array path.
pub struct ArrayBuffers {
    window: &'static mut ArrayWindow,
    scratch: &'static mut ArrayScratch,
}

impl ArrayBuffers {
    /// The statics, once (`main` is the only caller).
    pub fn take() -> Self {
        // SAFETY: called once from `main`; no interrupt handler touches these statics.
        unsafe {
            ArrayBuffers {
                window: &mut *addr_of_mut!(WINDOW),
                scratch: &mut *addr_of_mut!(SCRATCH),
            }
        }
    }
}

impl ArrayBuffers {
    /// The window and the scratch, for the bench's stages.
    pub fn parts(&mut self) -> (&ArrayWindow, &mut ArrayScratch) {
        (self.window, self.scratch)
    }
}

/// Why an array window was not classified.
pub enum ArrayFailure {
    /// The embedded data ends early (cannot happen for an index build.rs wrote).
    Missing,
    /// The window refused the frames.
    Window(ArrayWindowError),
    /// The window is not full after a window's frames (cannot happen either).
    NotFull,
    /// The classifier's reason.
    Classify(ArrayFeatureError),
}

impl core::fmt::Display for ArrayFailure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ArrayFailure::Missing => f.write_str("embedded window missing"),
            ArrayFailure::Window(e) => write!(f, "{e}"),
            ArrayFailure::NotFull => f.write_str("array window not full"),
            ArrayFailure::Classify(e) => write!(f, "{e}"),
        }
    }
}

/// Feeds the frames of window `index` into the (reset) window, `BLOCK` frames a transfer, each
/// where the stand-in DMA left it.
#[inline(never)]
pub fn stream(buffers: &mut ArrayBuffers, index: usize) -> Result<(), ArrayFailure> {
    buffers
        .window
        .reset(ARRAY_CHANNELS)
        .map_err(ArrayFailure::Window)?;
    let memory = dma_memory();
    let per_window = WINDOW_LEN * ARRAY_CHANNELS;
    for start in (0..WINDOW_LEN).step_by(BLOCK) {
        let at = index * per_window + start * ARRAY_CHANNELS;
        let block = memory
            .get(at..at + BLOCK * ARRAY_CHANNELS)
            .ok_or(ArrayFailure::Missing)?;
        buffers.window.extend(block).map_err(ArrayFailure::Window)?;
    }
    Ok(())
}

/// Classifies the streamed window.
#[inline(never)]
pub fn classify_streamed(
    table: &ArrayTable<'_>,
    buffers: &mut ArrayBuffers,
) -> Result<ArrayClassification, ArrayFailure> {
    if !buffers.window.is_full() {
        return Err(ArrayFailure::NotFull);
    }
    classify_array_window(table, buffers.window, buffers.scratch).map_err(ArrayFailure::Classify)
}

/// Streams and classifies every embedded window, printing a line each; returns the failures.
pub fn classify_all(table: &ArrayTable<'_>, buffers: &mut ArrayBuffers) -> usize {
    let mut failed = 0;
    for input in INPUTS {
        let result = match input.window {
            Ok(index) => stream(buffers, index).and_then(|()| classify_streamed(table, buffers)),
            Err(message) => {
                failed += 1;
                let mut line = Line::stderr();
                let _ = write!(line, "{}: ", Name(input.name));
                let _ = line.write_str(message);
                let _ = line.write_char('\n');
                continue;
            }
        };
        match result {
            Ok(c) => {
                let mut line = Line::stdout();
                let name = Name(input.name);
                let _ = write_array_line(&mut line, &name, &table.header().channels, &c);
                let _ = line.write_char('\n');
                if MODE == Mode::Bits {
                    let _ = line.write_str("bits ");
                    let _ = write_array_bits(&mut line, &name, &c);
                    let _ = line.write_char('\n');
                }
            }
            Err(e) => {
                failed += 1;
                let _ = writeln!(Line::stderr(), "{}: {e}", Name(input.name));
            }
        }
    }
    failed
}
