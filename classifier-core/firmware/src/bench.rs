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
//! - **Sizes**: from the linker's symbols: flash = vector table through `.rodata` plus the
//!   `.data` image, less the embedded windows (test input standing in for the ADC); static
//!   RAM = `.data` + `.bss` (+ `.uninit`); RAM = static RAM + peak stack.

use core::fmt::Write as _;
use core::ptr::{addr_of, read_volatile, write_volatile};

use classifier_core::config::WINDOW_LEN;
use classifier_core::library::Table;
use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;

use crate::output::Line;
use crate::{Buffers, INPUTS, LIBRARY_NAME, sample, stream_and_classify};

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

/// Runs the streaming path on every embedded window; prints the JSON line. Returns the number of
/// windows that failed.
pub fn run(table: &Table<'_>, buffers: &mut Buffers) -> usize {
    let clock = Clock::start();
    let t = clock.now();
    let overhead = clock.since(t);
    let t = clock.now();
    known_work();
    let known_ticks = clock.since(t).saturating_sub(overhead).max(1);
    let known = 2 * LOOPS as u64 + 1;
    // `checked_div` throughout: a division the compiler cannot prove nonzero links a panic path.
    let div = |a: u64, b: u64| a.checked_div(b).unwrap_or(0);
    let to_insns = |ticks: u32| div(ticks as u64 * known, known_ticks as u64);

    let (mut push_total, mut classify_total, mut max_window, mut n, mut failed) =
        (0u64, 0u64, 0u64, 0u64, 0usize);
    for input in INPUTS {
        let Ok(index) = input.window else {
            failed += 1;
            continue;
        };
        // Pushing alone (the same loop `stream_and_classify` runs), for the per-sample cost.
        buffers.window.reset();
        let t = clock.now();
        for s in 0..WINDOW_LEN {
            let _ = buffers.window.push(s as u64, sample(index, s));
        }
        let push = to_insns(clock.since(t).saturating_sub(overhead));
        let t = clock.now();
        let result = stream_and_classify(table, buffers, index);
        let total = to_insns(clock.since(t).saturating_sub(overhead));
        if result.is_err() {
            failed += 1;
            continue;
        }
        push_total += push;
        classify_total += total.saturating_sub(push);
        max_window = max_window.max(total);
        n += 1;
    }
    let n_div = n.max(1);
    let samples = n_div * WINDOW_LEN as u64;
    // Addresses of linker symbols, never dereferenced.
    // The embedded windows stand in for the ADC: they are not part of the firmware's size.
    let flash = addr(addr_of!(__sidata)) + addr(addr_of!(__edata))
        - addr(addr_of!(__sdata))
        - addr(addr_of!(__vector_table))
        - crate::SAMPLES.len();
    let static_ram = addr(addr_of!(_stack_end)) - addr(addr_of!(_ram_start));
    let stack = peak_stack();
    let _ = writeln!(
        Line::stdout(),
        "{{\"instructions_per_window\":{},\"instructions_per_window_max\":{},\
         \"push_instructions_per_sample\":{}.{:02},\"classify_instructions_per_window\":{},\
         \"windows\":{n},\"peak_stack_bytes\":{stack},\"flash_bytes\":{flash},\
         \"static_ram_bytes\":{static_ram},\"ram_bytes\":{},\"library\":\"{LIBRARY_NAME}\",\
         \"library_bytes\":{},\"method\":\"QEMU mps2-an386 -icount shift=0 (1 ns of virtual \
         time per instruction), SysTick at 25 MHz calibrated on a {known}-instruction loop \
         ({known_ticks} ticks); stack by painting; sizes from linker symbols\"}}",
        div(push_total + classify_total, n_div),
        max_window,
        div(push_total, samples),
        div(push_total * 100, samples) % 100,
        div(classify_total, n_div),
        static_ram + stack,
        crate::LIBRARY.len(),
    );
    failed
}
