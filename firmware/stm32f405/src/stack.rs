//! Stack high-water measurement by painting: a pattern is written into the free RAM
//! below the stack pointer, and after the measured code the deepest word that no longer
//! holds it gives the peak depth. Cannot: see writes that happen to store the pattern
//! itself, or use below the painted [`PAINT_WORDS`].
#![allow(unsafe_code)] // raw reads and writes of the free RAM below the stack pointer

/// Words painted below the stack pointer (8 KB; 24 KB with the on-board planner, whose
/// solve builds its problem on the stack).
pub const PAINT_WORDS: usize = if cfg!(feature = "replan") { 6144 } else { 2048 };
/// The painted word.
pub const PATTERN: u32 = 0xA5C3_5A3C;

extern "C" {
    /// End of .bss/.uninit: the lowest address the stack may reach (cortex-m-rt).
    static __sheap: u32;
}

/// Paints [`PAINT_WORDS`] words below the current stack pointer and returns that
/// pointer, the reference of [`scan`] (0 when the words would reach the statics).
/// Always inlined, so the pointer is the caller's: its own frame is not measured.
#[inline(always)]
pub fn paint() -> usize {
    let sp = cortex_m::register::msp::read() as usize;
    let heap = core::ptr::addr_of!(__sheap) as usize;
    let lo = sp - 4 * PAINT_WORDS;
    if lo <= heap {
        return 0;
    }
    for i in 1..=PAINT_WORDS {
        // SAFETY: the words below the stack pointer down to `lo` are free RAM above .bss
        // (checked against `__sheap`) and no interrupt is enabled that could use them.
        unsafe { core::ptr::write_volatile((sp - 4 * i) as *mut u32, PATTERN) };
    }
    sp
}

/// Depth (bytes below `sp`, a pointer [`paint`] returned) of the deepest word that no
/// longer holds the pattern; 0 for `sp` 0.
#[inline(always)]
pub fn scan(sp: usize) -> u32 {
    if sp == 0 {
        return 0;
    }
    for i in (1..=PAINT_WORDS).rev() {
        // SAFETY: the same words `paint` wrote.
        let w = unsafe { core::ptr::read_volatile((sp - 4 * i) as *const u32) };
        if w != PATTERN {
            return (4 * i) as u32;
        }
    }
    0
}
