//! classifier-core as firmware for a Cortex-M4F, run under QEMU's `mps2-an386` board.
//!
//! cortex-m-rt brings the startup (vector table with every Cortex-M exception, `.data`/`.bss`
//! initialisation, FPU enabled before `main` for the `eabihf` target). The library and the
//! windows are embedded by `build.rs`; each window takes the streaming path a sensor node would
//! take: its samples go into a static [`Window`] in DMA-sized blocks, then the ring is made
//! contiguous in place and classified with a static [`Spectrum`] as scratch
//! (`classify_window_with`), so RAM is those two 16 KiB buffers plus the stack. Output goes to
//! the host over semihosting; the exit status says whether every window was classified.
#![no_std]
#![no_main]

mod array;
mod bench;
mod output;

use core::fmt::Write as _;
use core::ptr::addr_of_mut;

use classifier_core::array::ArrayTable;
use classifier_core::classify::{Classification, classify_window_with};
use classifier_core::config::WINDOW_LEN;
use classifier_core::library::Table;
use classifier_core::spectrum::Spectrum;
use classifier_core::summary::{write_bits, write_line};
use classifier_core::window::Window;
use cortex_m_rt::entry;
use cortex_m_semihosting::debug::{self, EXIT_FAILURE, EXIT_SUCCESS};

use output::Line;

/// What the firmware prints (chosen at build time).
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The lines of `classifier file`.
    Text,
    /// Each text line followed by the same classification as exact bits.
    Bits,
    /// One JSON line of costs (instructions, stack, sizes).
    Bench,
}

/// One CSV file named on the `qemu.sh` command line.
pub struct Input {
    /// The name as given.
    pub name: &'static str,
    /// Index of its samples in [`SAMPLES`], or why the host could not read it.
    pub window: Result<usize, &'static str>,
}

include!(concat!(env!("OUT_DIR"), "/embedded.rs"));

static LIBRARY: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/library.lib"));
/// Word-aligned, as an ADC's DMA buffer would be: the block reads are word copies.
#[repr(C, align(4))]
struct Aligned<T: ?Sized>(T);
static SAMPLES_ALIGNED: &Aligned<[u8]> =
    &Aligned(*include_bytes!(concat!(env!("OUT_DIR"), "/windows.bin")));
static SAMPLES: &[u8] = &SAMPLES_ALIGNED.0;

static mut WINDOW: Window = Window::new();
static mut SPECTRUM: Spectrum = Spectrum::new();

/// The two 16 KiB buffers of the streaming path.
pub struct Buffers {
    window: &'static mut Window,
    spectrum: &'static mut Spectrum,
}

impl Buffers {
    /// The statics, once (`main` is the only caller).
    fn take() -> Self {
        // SAFETY: called once from `main`; no interrupt handler touches these statics.
        unsafe {
            Buffers {
                window: &mut *addr_of_mut!(WINDOW),
                spectrum: &mut *addr_of_mut!(SPECTRUM),
            }
        }
    }
}

/// The embedded samples as the `f32`s they are: the stand-in for the RAM an ADC's DMA fills.
/// The CPU copies nothing for a DMA transfer, so neither does the stand-in: the blocks are
/// handed to `Window::extend` where they lie.
pub(crate) fn dma_memory() -> &'static [f32] {
    // SAFETY: `SAMPLES` is 4-aligned (`Aligned`), immutable for the whole program and holds
    // little-endian `f32`s (the target's byte order); every bit pattern is a valid `f32`.
    unsafe { core::slice::from_raw_parts(SAMPLES.as_ptr().cast::<f32>(), SAMPLES.len() / 4) }
}

/// What a transfer past the end of the embedded data delivers: the window rejects it.
static NAN_BLOCK: [f32; BLOCK] = [f32::NAN; BLOCK];

/// Why a window was not classified.
pub enum Failure {
    Window(classifier_core::window::WindowError),
    NotReady(classifier_core::window::NotReady),
    Classify(classifier_core::ClassifyError),
}

impl core::fmt::Display for Failure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Failure::Window(e) => write!(f, "{e}"),
            Failure::NotReady(e) => write!(f, "{e}"),
            // Display only, not the `source()` chain: walking it needs `dyn Error` vtables, whose
            // Debug entries link core's `str` escaping and its panic paths. ClassifyError's
            // Display names its cause already.
            Failure::Classify(e) => write!(f, "{e}"),
        }
    }
}

/// The streaming path: push every sample of window `index`, then classify the full ring.
pub fn stream_and_classify(
    table: &Table<'_>,
    buffers: &mut Buffers,
    index: usize,
) -> Result<Classification, Failure> {
    stream(buffers, index)?;
    classify_streamed(table, buffers)
}

/// Samples per transfer of the stand-in ADC's DMA (a half buffer).
const BLOCK: usize = 32;
const _: () = assert!(WINDOW_LEN.is_multiple_of(BLOCK));

/// Feeds every sample of window `index` into the (reset) window in `BLOCK`-sample transfers, as
/// an ADC with DMA would (`Window::extend` on each half buffer where the DMA left it; one
/// `push` per sample is the same, only slower).
#[inline(never)]
pub fn stream(buffers: &mut Buffers, index: usize) -> Result<(), Failure> {
    buffers.window.reset();
    let memory = dma_memory();
    let mut first_error = None;
    for start in (0..WINDOW_LEN).step_by(BLOCK) {
        let at = index * WINDOW_LEN + start;
        let block = memory.get(at..at + BLOCK).unwrap_or(&NAN_BLOCK);
        if let Err(e) = buffers.window.extend(start as u64, block) {
            first_error.get_or_insert(e);
        }
    }
    match first_error {
        Some(e) => Err(Failure::Window(e)),
        None => Ok(()),
    }
}

/// Classifies the full window in place (`make_contiguous`, then the static spectrum scratch).
#[inline(never)]
pub fn classify_streamed(
    table: &Table<'_>,
    buffers: &mut Buffers,
) -> Result<Classification, Failure> {
    let samples = buffers
        .window
        .make_contiguous()
        .map_err(Failure::NotReady)?;
    classify_window_with(table, samples, buffers.spectrum, 0).map_err(Failure::Classify)
}

fn classify_all(table: &Table<'_>, buffers: &mut Buffers) -> usize {
    let mut failed = 0;
    for input in INPUTS {
        let result = match input.window {
            Ok(index) => stream_and_classify(table, buffers, index),
            Err(message) => {
                failed += 1;
                let _ = writeln!(Line::stderr(), "{}: {message}", input.name);
                continue;
            }
        };
        match result {
            Ok(c) => {
                let mut line = Line::stdout();
                let _ = write_line(&mut line, &input.name, &c);
                let _ = line.write_char('\n');
                if MODE == Mode::Bits {
                    let _ = line.write_str("bits ");
                    let _ = write_bits(&mut line, &input.name, &c);
                    let _ = line.write_char('\n');
                }
            }
            Err(e) => {
                failed += 1;
                let _ = writeln!(Line::stderr(), "{}: {e}", input.name);
            }
        }
    }
    failed
}

#[entry]
fn main() -> ! {
    if MODE == Mode::Bench {
        bench::paint_stack();
    }
    let failed = if ARRAY {
        // The library decoded in a frame of its own, then classified: postcard's temporaries
        // and the classification's frames are never on the stack together.
        match load_array_table() {
            Some(table) => run_array(table),
            None => refuse_library("embedded array library does not decode"),
        }
    } else {
        run_single()
    };
    if failed > 0 {
        report_failures(failed);
    }
    debug::exit(if failed > 0 {
        EXIT_FAILURE
    } else {
        EXIT_SUCCESS
    });
    halt()
}

/// The closing line on stderr, in a frame of its own: its line buffer is not under every frame
/// of the classification in `main`'s.
#[inline(never)]
fn report_failures(failed: usize) {
    let _ = writeln!(
        Line::stderr(),
        "Error: {failed} of {} files could not be classified",
        INPUTS.len()
    );
}

/// The decoded array library: its header (channels, scales, rules) is 0.9 KiB, which
/// would otherwise sit in `main`'s frame, under every frame of the classification.
static mut ARRAY_TABLE: Option<ArrayTable<'static>> = None;

/// Decodes the embedded array library into [`ARRAY_TABLE`], in a frame of its own (postcard's
/// temporaries are gone before the classification starts).
#[inline(never)]
fn load_array_table() -> Option<&'static ArrayTable<'static>> {
    // SAFETY: written once here, before anything reads it (`main` calls this once); no
    // interrupt handler touches it.
    let slot = unsafe { &mut *addr_of_mut!(ARRAY_TABLE) };
    ArrayTable::decode_into(LIBRARY, slot).ok()?;
    slot.as_ref()
}

/// The array classifier on every embedded window; returns the failures.
#[inline(never)]
fn run_array(table: &ArrayTable<'_>) -> usize {
    let mut buffers = array::ArrayBuffers::take();
    if MODE == Mode::Bench {
        bench::run_array(table, &mut buffers)
    } else {
        array::classify_all(table, &mut buffers)
    }
}

/// The single-sensor classifier on every embedded window; returns the failures.
fn run_single() -> usize {
    let mut buffers = Buffers::take();
    let table = match Table::decode(LIBRARY) {
        Ok(t) => t,
        Err(_) => {
            // build.rs decoded the same bytes, so this is unreachable in a finished build; the
            // error's Display is not used because its dt/f_max variants would link core's float
            // formatting (and its panic paths).
            let _ = writeln!(Line::stderr(), "embedded library does not decode");
            debug::exit(EXIT_FAILURE);
            halt()
        }
    };
    if MODE == Mode::Bench {
        bench::run(&table, &mut buffers)
    } else {
        classify_all(&table, &mut buffers)
    }
}

/// Says why the embedded library cannot be used and stops (build.rs decoded the same bytes, so
/// a finished build never gets here), in a frame of its own.
#[inline(never)]
fn refuse_library(why: &str) -> ! {
    let _ = writeln!(Line::stderr(), "{why}");
    debug::exit(EXIT_FAILURE);
    halt()
}

fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

/// Only reachable through a bug: the ELF check (`check-no-panic.sh`) fails the build if any
/// panic entry point is linked, so this handler should be dead code.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(EXIT_FAILURE);
    halt()
}
