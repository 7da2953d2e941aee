//! Firmware-shaped use of classifier-core: samples arrive one at a time from an "ADC" register,
//! a full window is classified against the embedded paper library (the ring is made contiguous
//! in place and the spectrum is a static, so RAM is two 16 KiB buffers plus stack), the label goes to an
//! "output" register. The registers are volatile accesses to made-up addresses so the optimiser
//! keeps the whole pipeline. Only for measuring `.text`/`.rodata`/`.bss`; see `size.sh`.
#![no_std]
#![no_main]

use core::ptr::{addr_of_mut, read_volatile, write_volatile};

use classifier_core::classify::classify_window_with;
use classifier_core::config::WINDOW_LEN;
use classifier_core::spectrum::Spectrum;
use classifier_core::{Window, default_library};

const ADC_DATA: *const f32 = 0x4001_2000 as *const f32;
const LABEL_OUT: *mut u8 = 0x4001_3000 as *mut u8;

static mut WINDOW: Window = Window::new();
static mut SPECTRUM: Spectrum = Spectrum::new();

#[unsafe(no_mangle)]
pub extern "C" fn Reset() -> ! {
    // SAFETY: single-threaded bare metal, no interrupts use these statics.
    let window = unsafe { &mut *addr_of_mut!(WINDOW) };
    let spectrum = unsafe { &mut *addr_of_mut!(SPECTRUM) };
    let table = default_library::paper();
    let mut seq = 0u64;
    loop {
        // SAFETY: a memory-mapped register on the (imaginary) part.
        let x = unsafe { read_volatile(ADC_DATA) };
        let _ = window.push(seq, x);
        seq += 1;
        if seq % WINDOW_LEN as u64 != 0 {
            continue;
        }
        if let Ok(samples) = window.make_contiguous() {
            let label = match &table {
                Ok(t) => match classify_window_with(t, samples, spectrum, 0) {
                    Ok(c) => c.label as u8,
                    Err(_) => 0xfe,
                },
                Err(_) => 0xff,
            };
            // SAFETY: as above.
            unsafe { write_volatile(LABEL_OUT, label) };
        }
    }
}

#[unsafe(link_section = ".vector_table.reset_vector")]
#[unsafe(no_mangle)]
pub static RESET_VECTOR: extern "C" fn() -> ! = Reset;

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
