//! On-target benchmark firmware (issue 9): every rfr component, and its peers, called many
//! times on recorded inputs, one measured *region* per call.
//!
//! Each call runs inside `rfr_bench_begin()` … `rfr_bench_end()`; after the calls of one
//! component `rfr_bench_flush()` runs, then one line is printed:
//!
//! ```text
//! bench <name> calls=<n> stack=<bytes> state=<bytes> cycles=<sum|-> [key=value …]
//! ```
//!
//! * **Instructions** (QEMU): the markers are seen by the TCG plugin
//!   `scripts/bench-target/insncount.c`, which counts executed instructions per address
//!   in every region and dumps the per-address mix at each flush
//!   (`scripts/bench-target.sh` runs it; `scripts/bench_report.py` turns it into tables).
//! * **Cycles** (real hardware): at start the DWT cycle counter is enabled (DEMCR.TRCENA,
//!   DWT_CTRL.CYCCNTENA) and used only if it advances; the markers read `DWT_CYCCNT`, so
//!   `cycles=` is the sum over the calls of (end − begin) minus nothing (the marker
//!   overhead is the `overhead` component's figure). QEMU's DWT reads 0: `cycles=-`.
//!   On a board the output still goes through semihosting, so run it under a debug probe
//!   that serves semihosting (OpenOCD, probe-rs); not tried on hardware (CI has none).
//! * **Stack**: before every 16th call the 8 KB below the stack pointer are painted with a
//!   pattern; afterwards the deepest overwritten word gives the peak depth of the call
//!   (including the harness's own call frames; `overhead` measures those).
//! * **State**: `size_of` the component's persistent object (filter, controller, solver).
//!
//! Inputs: the recorded simulated figure-8 of the on-target tests
//! (`rfr_stm32f405::cases::firmware_figure8`: IMU at 1 kHz, flow, ToF, motion capture)
//! replayed through the estimators and the firmware ABI, the host benchmarks' generators
//! for the controller, trajectory and matrix inputs, and the generated QP problems.
#![no_std]
#![no_main]

use core::fmt::Write as _;
use core::hint::black_box;
use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::DWT;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use panic_semihosting as _;
use rfr_stm32f405::stack;

#[cfg(feature = "firmware-c")]
#[path = "../bench/cpeer.rs"]
mod cpeer;
#[path = "../bench/inputs.rs"]
mod inputs;
#[path = "../bench/qp.rs"]
mod qp;
#[cfg(feature = "replan")]
#[path = "../bench/replan.rs"]
mod replan;
#[path = "../bench/suites.rs"]
mod suites;

static T_BEGIN: AtomicU32 = AtomicU32::new(0);
static T_END: AtomicU32 = AtomicU32::new(0);
static FLUSHES: AtomicU32 = AtomicU32::new(0);

/// Opens a region (the plugin starts counting at this function's first instruction).
#[no_mangle]
#[inline(never)]
pub extern "C" fn rfr_bench_begin() {
    T_BEGIN.store(DWT::cycle_count(), Ordering::SeqCst);
}

/// Closes a region (the plugin stops counting at this function's first instruction).
#[no_mangle]
#[inline(never)]
pub extern "C" fn rfr_bench_end() {
    T_END.store(DWT::cycle_count(), Ordering::SeqCst);
}

/// Ends one component: the plugin writes the per-address counts of its regions.
#[no_mangle]
#[inline(never)]
pub extern "C" fn rfr_bench_flush() {
    FLUSHES.fetch_add(1, Ordering::SeqCst);
}

/// One component's measurement: the calls, peak stack and (hardware) cycle sum.
pub struct Bench {
    name: &'static str,
    calls: u32,
    stack: u32,
    cycles: u64,
    hardware: bool,
    state: usize,
}

impl Bench {
    /// Starts a component (nothing is measured until [`Bench::call`]).
    pub fn new(name: &'static str) -> Self {
        Self {
            name,
            calls: 0,
            stack: 0,
            cycles: 0,
            hardware: HARDWARE.load(Ordering::Relaxed) != 0,
            state: 0,
        }
    }

    /// Adds the size of one of the component's persistent objects (RAM besides the
    /// stack) to its `state=` figure.
    pub fn state<T>(&mut self, _: &T) {
        self.state += core::mem::size_of::<T>();
    }

    /// Runs `f` once inside a measured region.
    #[inline(never)]
    pub fn call(&mut self, f: &mut dyn FnMut()) {
        let sp = if self.calls % 16 == 0 {
            stack::paint()
        } else {
            0
        };
        rfr_bench_begin();
        f();
        rfr_bench_end();
        if sp != 0 {
            self.stack = self.stack.max(stack::scan(sp));
        }
        let c = T_END
            .load(Ordering::SeqCst)
            .wrapping_sub(T_BEGIN.load(Ordering::SeqCst));
        self.cycles += u64::from(c);
        self.calls += 1;
    }

    /// Flushes the plugin's counts and prints the component's line.
    pub fn finish(self, extra: core::fmt::Arguments) {
        rfr_bench_flush();
        let mut out = Out;
        let _ = if self.hardware {
            write!(
                out,
                "bench {} calls={} stack={} state={} cycles={}",
                self.name, self.calls, self.stack, self.state, self.cycles
            )
        } else {
            write!(
                out,
                "bench {} calls={} stack={} state={} cycles=-",
                self.name, self.calls, self.stack, self.state
            )
        };
        let _ = out.write_fmt(extra);
        let _ = writeln!(out);
    }
}

/// Semihosting stdout (opened per write; QEMU keeps it cheap).
struct Out;

impl core::fmt::Write for Out {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        match hio::hstdout() {
            Ok(mut h) => h.write_all(s.as_bytes()).map_err(|_| core::fmt::Error),
            Err(()) => Err(core::fmt::Error),
        }
    }
}

/// 1 when the DWT cycle counter advances (real hardware), 0 under QEMU.
static HARDWARE: AtomicU32 = AtomicU32::new(0);

/// Enables DWT_CYCCNT (ARMv7-M ARM C1.8: DEMCR.TRCENA, then DWT_CTRL.CYCCNTENA) and
/// reports whether it counts.
fn enable_cycle_counter() -> bool {
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        return false;
    };
    cp.DCB.enable_trace();
    if !DWT::has_cycle_counter() {
        return false;
    }
    cp.DWT.enable_cycle_counter();
    let a = DWT::cycle_count();
    for _ in 0..64 {
        cortex_m::asm::nop();
    }
    DWT::cycle_count() != a
}

/// Known instruction sequences: the check (scripts/bench_report.py) requires exactly 100
/// instructions / 100 estimated cycles for 100 `nop`s and 10 instructions / 140 cycles for
/// 10 `vdiv.f32` — a test of the plugin, the harness subtraction and the cycle model.
fn calibration() {
    let mut b = Bench::new("calibration/nop100");
    for _ in 0..4 {
        // SAFETY: `nop`s only.
        b.call(&mut || unsafe {
            core::arch::asm!(
                ".rept 100",
                "nop",
                ".endr",
                options(nomem, nostack, preserves_flags)
            )
        });
    }
    b.finish(format_args!(""));
    let mut b = Bench::new("calibration/vdiv10");
    for _ in 0..4 {
        // SAFETY: arithmetic on two caller-saved FPU registers declared as clobbered.
        b.call(&mut || unsafe {
            core::arch::asm!(
                ".rept 10",
                "vdiv.f32 s0, s0, s1",
                ".endr",
                out("s0") _,
                out("s1") _,
                options(nomem, nostack, preserves_flags)
            )
        });
    }
    b.finish(format_args!(""));
}

#[entry]
fn main() -> ! {
    let hw = enable_cycle_counter();
    HARDWARE.store(u32::from(hw), Ordering::Relaxed);
    let mut out = Out;
    let _ = writeln!(
        out,
        "bench-target: counter {}",
        if hw {
            "DWT_CYCCNT"
        } else {
            "none (QEMU: instructions from the plugin)"
        }
    );
    // Calibration: an empty call through the same harness path.
    let mut b = Bench::new("overhead");
    for _ in 0..16 {
        b.call(&mut || black_box(()));
    }
    b.finish(format_args!(""));
    calibration();
    let ok = suites::run_all();
    #[cfg(feature = "replan")]
    let ok = replan::replan() && ok;
    let _ = writeln!(
        out,
        "bench-target: done ({})",
        if ok { "ok" } else { "FAILED" }
    );
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    #[allow(clippy::empty_loop)]
    loop {}
}
