//! Software-in-the-loop image: the firmware crate's C ABI flown in closed loop by the
//! host simulator (`mission::sil::SilFlightCode`), one stabilizer tick per request.
//!
//! The link is two host files opened through semihosting (QEMU `target=native` opens
//! them relative to its working directory): requests are read from `sil-req`, responses
//! written to `sil-resp` (named pipes created by the host), both in the word frames of
//! `firmware::sil`. Every request is applied through the exported functions in the
//! order of `mission::firmware_abi::AbiFlightCode`: init (reset, `rfr_estimator_init`,
//! the parameter block, `rfr_controller_init`, the test hooks, the launch pose), then per
//! tick the queue entries, `rfr_estimator_set_flying`, `rfr_estimator_step`,
//! `rfr_controller_step`, and on controller ticks the Crazyflie mixer
//! (`control::Mixer`). The image exits (status 0) when the host closes `sil-req`;
//! a panic exits with status 1 after printing its message (`panic-semihosting`). A fault
//! request (tests) panics, spins or answers a frame of the wrong magic.
//!
//! With the feature `replan`, a planner request starts the firmware's on-board plan of
//! the gates mission (later ticks take their setpoint from `rfr_planner_setpoint`, the
//! host's is ignored) or announces a moved gate and runs the planner task once
//! (`rfr_planner_gate`, `rfr_planner_run`), between two ticks as a lower-priority task
//! would; without it, planner requests are refused.
//!
//! Stack: 8 KB below the request loop's frame are painted at start; each response
//! carries the deepest overwritten word so far (the high-water mark of the flight,
//! frame decoding and encoding included).
//!
//! Instructions: each tick's flight code (queue entries through the controller step)
//! runs between `rfr_bench_begin()` and `rfr_bench_end()`, and on controller ticks the
//! mixer in a second such region, the markers of the benchmark firmware, so QEMU's
//! counting plugin (`scripts/bench-target/insncount.c`) writes one count per region;
//! `rfr_bench_flush()` runs once when the host closes the link. Cannot: count without
//! the plugin (the emulated DWT cycle counter reads 0).
#![no_std]
#![no_main]

use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::DWT;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio, nr, syscall};
use firmware::abi::{RfrControl, RfrSensorData, RfrState};
use firmware::ffi::*;
use firmware::sil::{self, Request, Response};
use panic_semihosting as _;
use rfr_stm32f405::stack;

/// Opens the host file `name` (NUL-terminated) in semihosting `mode`.
fn open(name: &str, mode: usize) -> Option<usize> {
    let b = name.as_bytes();
    // SAFETY: SYS_OPEN reads `len` bytes of the NUL-terminated name.
    match unsafe { syscall!(OPEN, b.as_ptr(), mode, b.len() - 1) } as isize {
        -1 => None,
        fd => Some(fd as usize),
    }
}

/// Fills `buf` from `fd`; false at end of file or on an error.
fn read_exact(fd: usize, buf: &mut [u8]) -> bool {
    let mut at = 0;
    while at < buf.len() {
        let want = buf.len() - at;
        // SAFETY: SYS_READ writes at most `want` bytes at the pointer; it returns the
        // number of bytes NOT read.
        let left = unsafe { syscall!(READ, fd, buf[at..].as_mut_ptr(), want) };
        if left >= want {
            return false;
        }
        at += want - left;
    }
    true
}

/// Writes all of `buf` to `fd`.
fn write_all(fd: usize, buf: &[u8]) -> bool {
    let mut at = 0;
    while at < buf.len() {
        let want = buf.len() - at;
        // SAFETY: SYS_WRITE reads `want` bytes at the pointer; it returns the number of
        // bytes NOT written.
        let left = unsafe { syscall!(WRITE, fd, buf[at..].as_ptr(), want) };
        if left >= want {
            return false;
        }
        at += want - left;
    }
    true
}

fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    #[allow(clippy::empty_loop)]
    loop {}
}

fn say(msg: &str) {
    if let Ok(mut out) = hio::hstdout() {
        let _ = out.write_all(msg.as_bytes());
    }
}

/// Internal status of a fault request's answer: sent with a wrong magic.
const MALFORMED: u32 = u32::MAX;

static T_BEGIN: AtomicU32 = AtomicU32::new(0);
static T_END: AtomicU32 = AtomicU32::new(0);
static FLUSHES: AtomicU32 = AtomicU32::new(0);

/// Opens a counted region (the plugin starts counting at its first instruction); the
/// same body as the benchmark firmware's, so the counts compare.
#[no_mangle]
#[inline(never)]
pub extern "C" fn rfr_bench_begin() {
    T_BEGIN.store(DWT::cycle_count(), Ordering::SeqCst);
}

/// Closes a counted region (the plugin stops counting at its first instruction).
#[no_mangle]
#[inline(never)]
pub extern "C" fn rfr_bench_end() {
    T_END.store(DWT::cycle_count(), Ordering::SeqCst);
}

/// The plugin writes the per-address counts summed over the flight's regions.
#[no_mangle]
#[inline(never)]
pub extern "C" fn rfr_bench_flush() {
    // Reads what the markers stored, so they stay distinct functions (identical bodies
    // would be merged into one address).
    let last = T_END
        .load(Ordering::SeqCst)
        .wrapping_sub(T_BEGIN.load(Ordering::SeqCst));
    FLUSHES.fetch_add(core::hint::black_box(last) | 1, Ordering::SeqCst);
}

/// The flight code's state between requests.
struct Session {
    state: RfrState,
    control: RfrControl,
    sensors: RfrSensorData,
    mixer: control::Mixer<f32>,
    /// Setpoints come from the on-board planner.
    #[cfg_attr(not(feature = "replan"), allow(dead_code))]
    planned: bool,
}

impl Session {
    fn log_counters() -> [u32; 3] {
        // SAFETY: the exported log static; plain old data, single-threaded.
        Response::counters_of(&unsafe { rfr_log_ptr().read_volatile() })
    }

    fn apply(&mut self, req: &Request) -> Response {
        match req {
            Request::Init { params, pose } => {
                firmware::app::reset_all();
                rfr_estimator_init();
                // SAFETY: the exported parameter static; plain old data.
                unsafe { rfr_params_ptr().write_volatile(*params) };
                rfr_controller_init();
                let status = if !(rfr_estimator_test() && rfr_controller_test()) {
                    sil::STATUS_INIT_FAILED
                } else if unsafe { rfr_log_ptr().read_volatile() }.param_rejects != 0 {
                    sil::STATUS_PARAMS_REFUSED
                // SAFETY: a valid, aligned reference.
                } else if !unsafe { rfr_estimator_push_measurement(pose) } {
                    sil::STATUS_POSE_REFUSED
                } else {
                    sil::STATUS_OK
                };
                *self = Self::new();
                Response {
                    status,
                    counters: Self::log_counters(),
                    ..Response::default()
                }
            }
            Request::Tick(t) => {
                rfr_bench_begin();
                for m in &t.queue[..t.n] {
                    // SAFETY: a valid, aligned reference.
                    unsafe { rfr_estimator_push_measurement(m) };
                }
                let g = &t.gyro_acc;
                // The host holds the last IMU sample between samples, as the flight code
                // does with `sensorData_t`.
                self.sensors.gyro.x = g[0];
                self.sensors.gyro.y = g[1];
                self.sensors.gyro.z = g[2];
                self.sensors.acc.x = g[3];
                self.sensors.acc.y = g[4];
                self.sensors.acc.z = g[5];
                rfr_estimator_set_flying(true);
                // The on-board plan's setpoint is flight code and counted; the host's is
                // used in place (a by-value copy here was counted as flight code).
                #[cfg(feature = "replan")]
                let planned = self.setpoint(t);
                #[cfg(feature = "replan")]
                let setpoint = &planned;
                #[cfg(not(feature = "replan"))]
                let setpoint = &t.setpoint;
                // SAFETY: valid, aligned references.
                unsafe {
                    rfr_estimator_step(&mut self.state, t.tick);
                    rfr_controller_step(
                        &mut self.control,
                        setpoint,
                        &self.sensors,
                        &self.state,
                        t.tick,
                    );
                }
                rfr_bench_end();
                let mut resp = Response {
                    tick: t.tick,
                    status: sil::STATUS_OK,
                    state: self.state,
                    control: self.control,
                    counters: Self::log_counters(),
                    ..Response::default()
                };
                if t.tick % firmware::app::CONTROL_DIVIDER == 0 {
                    let c = &self.control;
                    let torque = linalg::Vector3::new(c.torque[0], c.torque[1], c.torque[2]);
                    rfr_bench_begin();
                    let cmd = self.mixer.distribute(c.thrust_si, &torque, None);
                    rfr_bench_end();
                    resp.pwm = cmd.pwm;
                    resp.saturated = cmd.saturated;
                    resp.finite = cmd.forces.iter().all(|f| f.is_finite());
                }
                resp
            }
            Request::Fault { tick, kind } => match *kind {
                sil::FAULT_PANIC => panic!("sil: fault request at tick {tick}"),
                sil::FAULT_HANG =>
                {
                    #[allow(clippy::empty_loop)]
                    loop {}
                }
                _ => Response {
                    tick: *tick,
                    status: MALFORMED,
                    ..Response::default()
                },
            },
            Request::Plan(p) => Response {
                tick: p.tick,
                status: if self.plan(p) {
                    sil::STATUS_OK
                } else {
                    sil::STATUS_PLAN_REFUSED
                },
                state: self.state,
                control: self.control,
                counters: Self::log_counters(),
                ..Response::default()
            },
        }
    }

    /// The tick's setpoint: the host's, or the on-board plan's.
    #[cfg(feature = "replan")]
    fn setpoint(&self, t: &sil::TickRequest) -> firmware::abi::RfrSetpoint {
        let mut sp = t.setpoint;
        if self.planned {
            // SAFETY: a valid, aligned reference.
            unsafe { rfr_planner_setpoint(&mut sp, t.tick) };
        }
        sp
    }

    /// Applies a planner request; false when refused.
    #[cfg(feature = "replan")]
    fn plan(&mut self, p: &sil::PlanRequest) -> bool {
        match p.op {
            sil::PLAN_START => {
                self.planned = rfr_planner_init();
                self.planned
            }
            _ => {
                let [x, y, z] = p.position;
                self.planned
                    && rfr_planner_gate(p.gate, x, y, z)
                    && rfr_planner_run() == firmware::app::planner::RUN_REPLANNED
            }
        }
    }

    /// Without the on-board planner every planner request is refused.
    #[cfg(not(feature = "replan"))]
    fn plan(&mut self, _: &sil::PlanRequest) -> bool {
        false
    }

    fn new() -> Self {
        Self {
            state: RfrState::default(),
            control: RfrControl::default(),
            sensors: RfrSensorData::default(),
            mixer: control::Mixer::<f32>::crazyflie(),
            planned: false,
        }
    }
}

#[entry]
fn main() -> ! {
    let (Some(req), Some(resp)) = (
        open("sil-req\0", nr::open::R_BINARY),
        open("sil-resp\0", nr::open::W_TRUNC_BINARY),
    ) else {
        say("sil: cannot open sil-req / sil-resp\n");
        exit(false)
    };
    let sp = stack::paint();
    let mut session = Session::new();
    let mut inb = [0u8; sil::REQ_WORDS * 4];
    let mut words = [0u32; sil::REQ_WORDS];
    loop {
        if !read_exact(req, &mut inb) {
            rfr_bench_flush();
            exit(true); // the host closed the link
        }
        for (w, b) in words.iter_mut().zip(inb.chunks_exact(4)) {
            *w = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
        let out = match sil::decode_request(&words) {
            Some(r) => session.apply(&r),
            None => Response {
                tick: words[1],
                status: sil::STATUS_BAD_REQUEST,
                ..Response::default()
            },
        };
        let out = Response {
            stack: stack::scan(sp),
            ..out
        };
        let mut frame = sil::encode_response(&out);
        if out.status == MALFORMED {
            frame[0] = !sil::MAGIC_RESP; // the malformed answer of a fault request
        }
        let mut outb = [0u8; sil::RESP_WORDS * 4];
        for (b, w) in outb.chunks_exact_mut(4).zip(frame) {
            b.copy_from_slice(&w.to_le_bytes());
        }
        if !write_all(resp, &outb) {
            exit(false);
        }
    }
}
