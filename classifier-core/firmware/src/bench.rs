//! `--bench`: what the streaming path costs on the Cortex-M4F, as one JSON line.
//!
//! - **Instructions**: QEMU runs with `-icount shift=0`, so its virtual clock advances exactly
//!   1 ns per executed instruction, and SysTick (clocked from the 25 MHz system clock of
//!   `mps2-an386`) counts that virtual time: 40 instructions a tick. The ratio is calibrated at
//!   run time on a loop of exactly known length, and the cost of reading the counter is
//!   measured and subtracted. (The DWT
//!   cycle counter is not emulated by QEMU, and an emulator counts instructions, not cycles.)
//! - **Stack**: painted. Before anything else, `main` fills the free stack below its own frame
//!   with a pattern; afterwards the lowest overwritten word is the deepest the stack went.
//! - **Push**: `stream` hands `Window::extend` 32-sample blocks where they lie in the embedded
//!   samples, the stand-in for the RAM an ADC's DMA fills: the figure is the window's cost
//!   alone, as on a board where the DMA controller, not the CPU, moves the samples.
//! - **Sizes**: from the linker's symbols: flash = vector table through `.rodata` plus the
//!   `.data` image, less the embedded windows (test input standing in for the ADC); static
//!   RAM = `.data` + `.bss` (+ `.uninit`); RAM = static RAM + peak stack.

use core::fmt::Write as _;
use core::ptr::{addr_of, read_volatile, write_volatile};

use classifier_core::config::WINDOW_LEN;
use classifier_core::library::Table;
use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;

use classifier_core::array::{ArrayTable, decide, window_features};

use crate::array::{self, ArrayBuffers};
use crate::output::Line;
use crate::{Buffers, INPUTS, LIBRARY_NAME, classify_streamed, stream};

const PAINT: u32 = 0xA5A5_5A5A;
/// Free stack left unpainted under `paint_stack`'s own frame.
const MARGIN: usize = 64;
/// Turns of the calibration loop (fits `movw`): 100,001 instructions, 2,500 ticks nominal.
const LOOPS: u32 = 50_000;

unsafe extern "C" {
    static __vector_table: u32;
    static __sidata: u32;
    static __sdata: u32;
    static __edata: u32;
    static _ram_start: u32;
    static _stack_end: u32;
    static _stack_start: u32;
}

fn addr(p: *const u32) -> usize {
    p as usize
}

/// Fills the stack from its lowest address to just under the caller's frame with [`PAINT`].
#[inline(never)]
pub fn paint_stack() {
    let sp = cortex_m::register::msp::read() as usize;
    let mut p = addr(addr_of!(_stack_end));
    while p + MARGIN < sp {
        // SAFETY: [_stack_end, sp - MARGIN) is stack no frame uses yet.
        unsafe { write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Deepest stack use since [`paint_stack`], in bytes from the top of RAM.
fn peak_stack() -> usize {
    let top = addr(addr_of!(_stack_start));
    let mut p = addr(addr_of!(_stack_end));
    // SAFETY: reads of painted stack memory below the current frame.
    while p < top && unsafe { read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

/// SysTick as a free-running down-counter of virtual time.
struct Clock(SYST);

impl Clock {
    fn start() -> Self {
        // SAFETY: the bench is the only user of SysTick.
        let mut syst = unsafe { cortex_m::Peripherals::steal() }.SYST;
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00FF_FFFF);
        syst.clear_current();
        syst.enable_counter();
        Clock(syst)
    }

    fn now(&self) -> u32 {
        SYST::get_current()
    }

    /// Ticks from `earlier` to now (the counter counts down, 24 bits).
    fn since(&self, earlier: u32) -> u32 {
        earlier.wrapping_sub(self.now()) & 0x00FF_FFFF
    }
}

/// Executes exactly `2 * LOOPS + 1` instructions (`mov`, then `subs`/`bne` per turn).
#[inline(always)]
fn known_work() {
    // SAFETY: a register-only countdown loop; touches no memory and no stack.
    unsafe {
        core::arch::asm!(
            "mov {n}, #{loops}",
            "2:",
            "subs {n}, #1",
            "bne 2b",
            n = out(reg) _,
            loops = const LOOPS,
            options(nomem, nostack),
        )
    };
}

/// 32-bit arithmetic throughout: 64-bit division and printing would add 1.1 KiB of library
/// code to the image whose flash this measures. `checked_div` throughout: a division the
/// compiler cannot prove nonzero links a panic path.
fn div(a: u32, b: u32) -> u32 {
    a.checked_div(b).unwrap_or(0)
}

/// SysTick ticks to instructions, calibrated on [`known_work`].
struct Calibration {
    /// Ticks of reading the clock twice.
    overhead: u32,
    known_ticks: u32,
    per_tick: u32,
    extra: u32,
}

impl Calibration {
    fn measure(clock: &Clock) -> Self {
        let t = clock.now();
        let overhead = clock.since(t);
        let t = clock.now();
        known_work();
        let known_ticks = clock.since(t).saturating_sub(overhead).max(1);
        let known = KNOWN;
        Calibration {
            overhead,
            known_ticks,
            per_tick: div(known, known_ticks),
            extra: known % known_ticks,
        }
    }

    /// Instructions since `t`: ticks * known / known_ticks without a 64-bit product (the
    /// quotient's part is exact, the remainder's product fits: a span under 2^19 ticks times a
    /// remainder under 2^13).
    fn since(&self, clock: &Clock, t: u32) -> u32 {
        let ticks = clock.since(t).saturating_sub(self.overhead);
        ticks
            .saturating_mul(self.per_tick)
            .saturating_add(div(ticks.saturating_mul(self.extra), self.known_ticks))
    }
}

/// Instructions of the calibration loop.
const KNOWN: u32 = 2 * LOOPS + 1;

/// Push and classify instructions over the windows that were classified.
#[derive(Default)]
struct Totals {
    push: u32,
    classify: u32,
    max_window: u32,
    windows: u32,
    failed: usize,
}

impl Totals {
    fn add(&mut self, push: u32, classify: u32, ok: bool) {
        if !ok {
            self.failed += 1;
            return;
        }
        self.push = self.push.saturating_add(push);
        self.classify = self.classify.saturating_add(classify);
        self.max_window = self.max_window.max(push.saturating_add(classify));
        self.windows += 1;
    }

    fn mean(&self) -> u32 {
        div(self.push.saturating_add(self.classify), self.windows.max(1))
    }

    /// Push instructions per unit (sample or frame) as whole and hundredths.
    fn push_per(&self, units_per_window: u32) -> (u32, u32) {
        let units = self.windows.max(1).saturating_mul(units_per_window);
        (
            div(self.push, units),
            div((self.push % units.max(1)) * 100, units),
        )
    }
}

/// Flash (without the embedded windows, which stand in for the ADC), static RAM and peak
/// stack, from the linker's symbols (addresses, never dereferenced) and the painted stack.
fn sizes() -> (usize, usize, usize) {
    let flash = addr(addr_of!(__sidata)) + addr(addr_of!(__edata))
        - addr(addr_of!(__sdata))
        - addr(addr_of!(__vector_table))
        - crate::SAMPLES.len();
    let static_ram = addr(addr_of!(_stack_end)) - addr(addr_of!(_ram_start));
    (flash, static_ram, peak_stack())
}

/// The JSON's last keys: the library's name by `write_str` (`{}` of a `str` links core's
/// padding code, 0.6 KiB, for nothing).
fn finish(line: &mut Line) {
    let _ = line.write_str(",\"library\":\"");
    let _ = line.write_str(LIBRARY_NAME);
    let _ = line.write_str("\"}\n");
}

/// Runs the streaming path on every embedded window; prints the JSON line. Returns the number of
/// windows that failed.
pub fn run(table: &Table<'_>, buffers: &mut Buffers) -> usize {
    let clock = Clock::start();
    let cal = Calibration::measure(&clock);
    let mut totals = Totals::default();
    for input in INPUTS {
        let Ok(index) = input.window else {
            totals.failed += 1;
            continue;
        };
        let t = clock.now();
        let streamed = stream(buffers, index);
        let push = cal.since(&clock, t);
        let t = clock.now();
        let result = streamed.and_then(|()| classify_streamed(table, buffers));
        let classify = cal.since(&clock, t);
        totals.add(push, classify, result.is_ok());
    }
    let phases = phases(table, buffers, &clock, &cal);
    let (flash, static_ram, stack) = sizes();
    let (push_whole, push_hundredths) = totals.push_per(WINDOW_LEN as u32);
    let n = totals.windows;
    let (known, known_ticks) = (KNOWN, cal.known_ticks);
    let mut line = Line::stdout();
    let _ = write!(
        line,
        "{{\"instructions_per_window\":{},\"instructions_per_window_max\":{},\
         \"push_instructions_per_sample\":{push_whole}.{push_hundredths:02},\
         \"classify_instructions_per_window\":{},\
         \"phases_first_window\":{{\"spectrum\":{},\"moments\":{},\"fit\":{},\"knn\":{}}},\
         \"windows\":{n},\"peak_stack_bytes\":{stack},\"flash_bytes\":{flash},\
         \"static_ram_bytes\":{static_ram},\"ram_bytes\":{},\"library_bytes\":{},\"method\":\"QEMU mps2-an386 -icount shift=0 (1 ns of virtual \
         time per instruction), SysTick at 25 MHz calibrated on a {known}-instruction loop \
         ({known_ticks} ticks); push: Window::extend on 32-sample blocks in place (DMA stand-in, \
         no copy); stack by painting; sizes from linker symbols\"",
        totals.mean(),
        totals.max_window,
        div(totals.classify, n.max(1)),
        phases[0],
        phases[1],
        phases[2],
        phases[3],
        static_ram + stack,
        crate::LIBRARY.len(),
    );
    finish(&mut line);
    totals.failed
}

/// [`run`] for the array path: frames into the channel buffers in blocks, then classify.
pub fn run_array(table: &ArrayTable<'_>, buffers: &mut ArrayBuffers) -> usize {
    let clock = Clock::start();
    let cal = Calibration::measure(&clock);
    let mut totals = Totals::default();
    for input in INPUTS {
        let Ok(index) = input.window else {
            totals.failed += 1;
            continue;
        };
        let t = clock.now();
        let streamed = array::stream(buffers, index);
        let push = cal.since(&clock, t);
        let t = clock.now();
        let result = streamed.and_then(|()| array::classify_streamed(table, buffers));
        let classify = cal.since(&clock, t);
        totals.add(push, classify, result.is_ok());
    }
    let [features, decide] = array_phases(table, buffers, &clock, &cal);
    let (flash, static_ram, stack) = sizes();
    let (push_whole, push_hundredths) = totals.push_per(WINDOW_LEN as u32);
    let n = totals.windows;
    let (known, known_ticks) = (KNOWN, cal.known_ticks);
    let mut line = Line::stdout();
    let _ = write!(
        line,
        "{{\"instructions_per_window\":{},\"instructions_per_window_max\":{},\
         \"push_instructions_per_frame\":{push_whole}.{push_hundredths:02},\
         \"classify_instructions_per_window\":{},\
         \"phases_first_window\":{{\"features\":{features},\"decide\":{decide}}},\"channels\":{},\
         \"windows\":{n},\"peak_stack_bytes\":{stack},\"flash_bytes\":{flash},\
         \"static_ram_bytes\":{static_ram},\"ram_bytes\":{},\"library_bytes\":{},\"method\":\"QEMU mps2-an386 -icount shift=0 (1 ns of virtual \
         time per instruction), SysTick at 25 MHz calibrated on a {known}-instruction loop \
         ({known_ticks} ticks); push: ArrayWindow::extend on {}-frame blocks in place (DMA stand-in, \
         no copy); stack by painting; sizes from linker symbols\"",
        totals.mean(),
        totals.max_window,
        div(totals.classify, n.max(1)),
        crate::ARRAY_CHANNELS,
        static_ram + stack,
        crate::LIBRARY.len(),
        array::BLOCK,
    );
    finish(&mut line);
    totals.failed
}

/// Instructions of the array classification's two stages on the first embedded window, each
/// run alone: the features (health, the lead's field features, demodulation of every channel)
/// and the decision (kNN over the library, vote, estimates).
fn array_phases(
    table: &ArrayTable<'_>,
    buffers: &mut ArrayBuffers,
    clock: &Clock,
    cal: &Calibration,
) -> [u32; 2] {
    let Some(index) = INPUTS.iter().find_map(|i| i.window.ok()) else {
        return [0; 2];
    };
    if array::stream(buffers, index).is_err() {
        return [0; 2];
    }
    let (window, scratch) = buffers.parts();
    let t = clock.now();
    let features = window_features(&table.header().channels, window, scratch);
    let t_features = cal.since(clock, t);
    let Ok(features) = features else {
        return [t_features, 0];
    };
    let t = clock.now();
    core::hint::black_box(decide(table, features));
    [t_features, cal.since(clock, t)]
}

/// Instructions of the classification's stages on the first embedded window, each run alone:
/// spectrum (copy, mean, FFT, amplitudes), moments (a second pass for the sign rule and the
/// enhanced set), the Gaussian fit, the kNN query. Where the time goes, for the README.
fn phases(table: &Table<'_>, buffers: &mut Buffers, clock: &Clock, cal: &Calibration) -> [u32; 4] {
    use classifier_core::config::F_MAX;
    let Some(index) = INPUTS.iter().find_map(|i| i.window.ok()) else {
        return [0; 4];
    };
    if stream(buffers, index).is_err() {
        return [0; 4];
    }
    let Ok(samples) = buffers.window.make_contiguous() else {
        return [0; 4];
    };
    let time = |f: &mut dyn FnMut()| {
        let t = clock.now();
        f();
        cal.since(clock, t)
    };
    let set = table.feature_set();
    let spectrum = &mut *buffers.spectrum;
    let t_spectrum = time(&mut || {
        let _ = core::hint::black_box(spectrum.recompute(samples, set.taper()));
    });
    let t_moments = time(&mut || {
        core::hint::black_box(classifier_core::features::moments(samples));
    });
    let mut fit = None;
    let t_fit = time(&mut || {
        fit = classifier_core::fit::fit_gaussian(spectrum.amplitudes(), spectrum.df(), F_MAX).ok();
    });
    let features = classifier_core::features::extract_from_spectrum(samples, spectrum, set);
    let t_knn = time(&mut || {
        if let Ok(e) = &features {
            let _ = core::hint::black_box(classifier_core::knn::nearest(
                table,
                e.features.as_slice(),
                table.default_k(),
            ));
        }
    });
    core::hint::black_box(fit);
    [t_spectrum, t_moments, t_fit, t_knn]
}
