//! Software-in-the-loop: [`SilFlightCode`] flies the mission with the firmware crate's C
//! ABI running on the STM32F405 image (`firmware/stm32f405`, binary `sil`) under
//! `qemu-system-arm -M netduinoplus2`. Each 1 kHz tick the host sends the tick's inputs
//! exactly as [`crate::firmware_abi::AbiFlightCode`] builds them (queue entries in the
//! firmware's units, `sensorData_t`'s IMU sample, the setpoint) and waits for the guest's
//! estimate, command and mixer PWM: the guest computes one tick per request, so the
//! flight does not depend on the machine's speed.
//!
//! The link is two named pipes in a fresh temporary directory, QEMU's working directory,
//! which the guest opens through semihosting (`target=native`); the frames are
//! [`firmware::sil`]'s. The parameter block is the one the ABI flight writes (found by
//! starting an `AbiFlightCode` on the host, so a SIL flight also waits for the ABI's
//! process-wide lock to be free for a moment).
//!
//! A guest that answers no tick within [`SilOptions::tick_timeout`], exits (a panic) or
//! answers with a malformed frame ends the flight with an error naming the tick. Unix
//! only (named pipes). Cannot: the MEKF's covariance (no NEES), other estimators.

use crate::firmware_abi::{
    axis, flight_params, lab_queue, launch_pose, queue, refused, setpoint, OnBoardPlanning, QUEUE,
};
use crate::flight::{EstimatorKind, FlightConfig};
use crate::flight_code::{f64q, Actuation, FlightCode, FlightCodeStats, Readings};
use anyhow::{bail, Context, Result};
use firmware::abi::RfrAxis3;
use firmware::sil::{self, Response, RESP_WORDS};
use linalg::{Quaternion, Vector3};
use sim::QuadrotorState;
use std::fs::File;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// Where the SIL image is and how long the guest may take.
#[derive(Clone, Debug)]
pub struct SilOptions {
    /// The `sil` ELF of `firmware/stm32f405`.
    pub image: PathBuf,
    /// Longest wait for one tick's response (the first includes QEMU's start).
    pub tick_timeout: Duration,
    /// Bound on the whole QEMU run (`timeout`'s limit).
    pub run_timeout: Duration,
    /// The emulator to run (`qemu-system-arm`, found on `PATH`).
    pub qemu: PathBuf,
}

/// Build command of the SIL image, for error messages.
pub const BUILD_HINT: &str =
    "(cd firmware/stm32f405 && cargo build --release --bin sil --features replan), or set RFR_SIL_IMAGE";

impl SilOptions {
    /// The image at `RFR_SIL_IMAGE`, else the release build of this checkout; the tick
    /// timeout from `RFR_SIL_TICK_TIMEOUT` (seconds, default 10), the run's bound from
    /// `RFR_SIL_TIMEOUT` (seconds, default 1800), the emulator from `RFR_SIL_QEMU`
    /// (default `qemu-system-arm`).
    pub fn from_env() -> Self {
        let secs = |var: &str, default: f64| {
            std::env::var(var)
                .ok()
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v > 0.0)
                .map_or(Duration::from_secs_f64(default), Duration::from_secs_f64)
        };
        let image = std::env::var_os("RFR_SIL_IMAGE").map_or_else(
            || {
                PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                    .join("../firmware/stm32f405/target/thumbv7em-none-eabihf/release/sil")
            },
            PathBuf::from,
        );
        Self {
            image,
            tick_timeout: secs("RFR_SIL_TICK_TIMEOUT", 10.0),
            run_timeout: secs("RFR_SIL_TIMEOUT", 1800.0),
            qemu: std::env::var_os("RFR_SIL_QEMU")
                .map_or_else(|| PathBuf::from("qemu-system-arm"), PathBuf::from),
        }
    }
}

/// The firmware's C ABI on the emulated STM32F405 as the flight code of a mission
/// (module docs).
#[derive(Debug)]
pub struct SilFlightCode {
    child: Child,
    dir: PathBuf,
    /// Write end of the request pipe; closing it ends the guest.
    req: Option<File>,
    resp_rx: Receiver<std::io::Result<Vec<u8>>>,
    /// Write end of the response pipe, kept to wake the reader thread at the end.
    resp_wake: File,
    reader: Option<std::thread::JoinHandle<()>>,
    sensors: [f32; 6],
    counters: [u32; 3],
    stack: u32,
    failure: Option<String>,
    tick_timeout: Duration,
    planning: Option<OnBoardPlanning>,
}

fn make_fifo(path: &std::path::Path) -> Result<()> {
    let ok = Command::new("mkfifo")
        .arg(path)
        .status()
        .with_context(|| format!("cannot run mkfifo for {}", path.display()))?
        .success();
    if !ok {
        bail!("mkfifo {} failed", path.display());
    }
    Ok(())
}

fn to_bytes<const N: usize>(words: &[u32; N]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

impl SilFlightCode {
    /// Starts QEMU on `opts.image` and initialises the guest's flight code for `config`
    /// and a vehicle at rest at `x0` (the parameter block and launch pose of
    /// [`crate::firmware_abi::AbiFlightCode::new`]).
    ///
    /// # Errors
    /// Another estimator than the MEKF, QEMU or the image missing, or the guest refusing
    /// the init request.
    pub fn new(config: &FlightConfig, x0: &QuadrotorState<f64>, opts: &SilOptions) -> Result<Self> {
        if config.estimator != EstimatorKind::Mekf {
            bail!(
                "the firmware ABI runs the MEKF only, not {:?}",
                config.estimator
            );
        }
        let params = flight_params(config, x0)?;
        if !opts.image.is_file() {
            bail!(
                "SIL image not found at {}; build it with {BUILD_HINT}",
                opts.image.display()
            );
        }
        match Command::new(&opts.qemu)
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
        {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
                "{} not found: install QEMU's ARM system emulator \
                 (Debian/Ubuntu: apt-get install qemu-system-arm; scripts/test.sh's setup does)",
                opts.qemu.display()
            ),
            Err(e) => bail!("cannot run {}: {e}", opts.qemu.display()),
            Ok(_) => {}
        }
        let image = opts
            .image
            .canonicalize()
            .with_context(|| format!("SIL image {}", opts.image.display()))?;

        static SESSION: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = SESSION.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("rfr-sil-{}-{n}", std::process::id()));
        if dir.exists() {
            std::fs::remove_dir_all(&dir).ok();
        }
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        make_fifo(&dir.join("sil-req"))?;
        make_fifo(&dir.join("sil-resp"))?;
        // Read-write opens of a FIFO never block (Linux), whoever opens the other end.
        let rw = |name: &str| {
            File::options()
                .read(true)
                .write(true)
                .open(dir.join(name))
                .with_context(|| format!("cannot open {name}"))
        };
        let req = rw("sil-req")?;
        let resp = rw("sil-resp")?;
        let resp_wake = resp.try_clone()?;

        let child = Command::new("timeout")
            .arg(format!("{}", opts.run_timeout.as_secs().max(1)))
            .arg(&opts.qemu)
            .args(["-M", "netduinoplus2", "-nographic", "-monitor", "none"])
            .args(["-serial", "none"])
            .args(["-semihosting-config", "enable=on,target=native"])
            .arg("-kernel")
            .arg(&image)
            .current_dir(&dir)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .context("cannot start `timeout qemu-system-arm`")?;

        let (tx, resp_rx) = mpsc::channel();
        let reader = std::thread::spawn(move || {
            let mut resp = resp;
            loop {
                let mut buf = vec![0u8; RESP_WORDS * 4];
                let r = resp.read_exact(&mut buf).map(|()| buf);
                let stop = r.is_err();
                if tx.send(r).is_err() || stop {
                    return;
                }
            }
        });
        let mut code = Self {
            child,
            dir,
            req: Some(req),
            resp_rx,
            resp_wake,
            reader: Some(reader),
            sensors: [0.0; 6],
            counters: [0; 3],
            stack: 0,
            failure: None,
            tick_timeout: opts.tick_timeout,
            planning: None,
        };
        let init = sil::encode_init(&params, &launch_pose(x0));
        let r = code.exchange(&to_bytes(&init), 0, "init")?;
        match r.status {
            sil::STATUS_OK => {}
            sil::STATUS_INIT_FAILED => bail!("the firmware's init or test hooks failed (SIL)"),
            sil::STATUS_PARAMS_REFUSED => {
                bail!("the firmware refused the flight's gains or mass (SIL)")
            }
            sil::STATUS_POSE_REFUSED => {
                bail!("the firmware's estimator refused the launch pose (SIL)")
            }
            s => bail!("SIL guest answered init with status {s}"),
        }
        code.counters = r.counters;
        Ok(code)
    }

    /// [`SilFlightCode::new`] with on-board planning in the lab set-up
    /// ([`OnBoardPlanning`]; the image must be built with the feature `replan`).
    ///
    /// # Errors
    /// As [`SilFlightCode::new`], or the guest refused to plan the mission.
    pub fn with_planning(
        config: &FlightConfig,
        x0: &QuadrotorState<f64>,
        opts: &SilOptions,
        planning: OnBoardPlanning,
    ) -> Result<Self> {
        let mut code = Self::new(config, x0, opts)?;
        let req = sil::encode_plan(&sil::PlanRequest {
            tick: 0,
            op: sil::PLAN_START,
            gate: 0,
            position: [0.0; 3],
        });
        let r = code.exchange(&to_bytes(&req), 0, "the plan request")?;
        if r.status != sil::STATUS_OK {
            bail!(
                "the SIL guest refused to plan the gates mission on board (status {}); \
                 build the image with `--features replan`",
                r.status
            );
        }
        code.planning = Some(planning);
        Ok(code)
    }

    /// Announces the gate moves due after tick `tick` to the guest's planner.
    fn announce(&mut self, tick: u32) -> Result<()> {
        let due: Vec<_> = match &self.planning {
            Some(p) => p.due(tick).copied().collect(),
            None => return Ok(()),
        };
        for (_, gate, position) in due {
            let req = sil::encode_plan(&sil::PlanRequest {
                tick,
                op: sil::PLAN_GATE,
                gate,
                position,
            });
            let r = self.exchange(&to_bytes(&req), tick, "a gate announcement")?;
            if r.status != sil::STATUS_OK {
                bail!(
                    "{}",
                    refused(tick, gate, &format!("SIL status {}", r.status))
                );
            }
        }
        Ok(())
    }

    /// Deepest stack use of the guest's flight code so far, below the request loop's
    /// frame (bytes; 0 when the image could not measure it).
    pub fn stack_high_water(&self) -> u32 {
        self.stack
    }

    /// The guest's output so far (after it stopped), last line only.
    fn guest_output(&mut self) -> String {
        let mut out = String::new();
        if let Some(o) = self.child.stdout.as_mut() {
            o.read_to_string(&mut out).ok();
        }
        if let Some(e) = self.child.stderr.as_mut() {
            e.read_to_string(&mut out).ok();
        }
        out.lines()
            .rev()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("no output")
            .trim()
            .to_string()
    }

    /// Sends one request and waits for its response.
    fn exchange(&mut self, req: &[u8], tick: u32, what: &str) -> Result<Response> {
        let sent = match self.req.as_mut() {
            Some(f) => f.write_all(req),
            None => Err(std::io::ErrorKind::BrokenPipe.into()),
        };
        if let Err(e) = sent {
            bail!("SIL link broken at {what} (tick {tick}): {e}");
        }
        let start = Instant::now();
        let bytes = loop {
            match self.resp_rx.recv_timeout(Duration::from_millis(20)) {
                Ok(Ok(b)) => break b,
                Ok(Err(e)) => bail!("SIL link broken at {what} (tick {tick}): {e}"),
                Err(RecvTimeoutError::Disconnected) => {
                    bail!("SIL link broken at {what} (tick {tick})")
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
            if let Ok(Some(status)) = self.child.try_wait() {
                let out = self.guest_output();
                bail!("SIL guest stopped at {what} (tick {tick}), {status}: {out}");
            }
            if start.elapsed() > self.tick_timeout {
                bail!(
                    "SIL guest did not answer {what} (tick {tick}) within {:.1} s (hung?)",
                    self.tick_timeout.as_secs_f64()
                );
            }
        };
        let mut words = [0u32; RESP_WORDS];
        for (w, b) in words.iter_mut().zip(bytes.chunks_exact(4)) {
            *w = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
        match sil::decode_response(&words) {
            Some(r) if r.tick == tick && r.status != sil::STATUS_BAD_REQUEST => Ok(r),
            Some(r) if r.status == sil::STATUS_BAD_REQUEST => {
                bail!("SIL guest refused the request of {what} (tick {tick}) as malformed")
            }
            _ => bail!("SIL guest sent a malformed response to {what} (tick {tick})"),
        }
    }

    fn tick(&mut self, r: &Readings, reference: &planning::FlatOutput<f64>) -> Result<Response> {
        let tick = r.tick as u32;
        let (entries, n) = if self.planning.is_some() {
            lab_queue(r, tick)
        } else {
            queue(r, tick)
        };
        debug_assert!(n <= QUEUE);
        if let Some((gyro, acc, _)) = r.imu {
            let g = axis(&gyro, 180.0 / core::f64::consts::PI);
            let a = axis(&acc, 1.0 / estimators::units::GRAVITY);
            let RfrAxis3 { x, y, z } = g;
            let RfrAxis3 {
                x: ax,
                y: ay,
                z: az,
            } = a;
            self.sensors = [x, y, z, ax, ay, az];
        }
        let req = sil::encode_tick(
            tick,
            &entries[..n],
            self.sensors,
            &setpoint(reference, tick),
        );
        let resp = self.exchange(&to_bytes(&req), tick, "a tick")?;
        self.announce(tick)?;
        Ok(resp)
    }
}

impl FlightCode for SilFlightCode {
    fn step(&mut self, r: &Readings, reference: &planning::FlatOutput<f64>) -> Option<Actuation> {
        if self.failure.is_some() {
            return None;
        }
        let resp = match self.tick(r, reference) {
            Ok(resp) => resp,
            Err(e) => {
                self.failure = Some(format!("{e:#}"));
                return None;
            }
        };
        self.counters = resp.counters;
        self.stack = self.stack.max(resp.stack);
        if resp.tick % firmware::app::CONTROL_DIVIDER != 0 {
            return None;
        }
        let s = &resp.state;
        let c = &resp.control;
        let p = |v: &firmware::abi::RfrVec3| {
            Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
        };
        let q = &s.attitude_quaternion;
        Some(Actuation {
            pwm: resp.pwm,
            saturated: resp.saturated,
            finite: resp.finite,
            p_est: p(&s.position),
            v_est: p(&s.velocity),
            q_est: f64q(&Quaternion::new(q.w, q.x, q.y, q.z)),
            thrust: f64::from(c.thrust_si),
            torque: Vector3::new(
                f64::from(c.torque[0]),
                f64::from(c.torque[1]),
                f64::from(c.torque[2]),
            ),
        })
    }

    fn stats(&self) -> FlightCodeStats {
        let [faults, gated, rejected] = self.counters;
        FlightCodeStats {
            controller_faults: faults,
            estimator_rejections: u64::from(gated) + u64::from(rejected),
        }
    }

    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }
}

impl Drop for SilFlightCode {
    fn drop(&mut self) {
        // End of input: a guest waiting for a request exits by itself.
        drop(self.req.take());
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(2) {
            if !matches!(self.child.try_wait(), Ok(None)) {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        if let Ok(None) = self.child.try_wait() {
            // SIGTERM, which `timeout` passes on to QEMU (a SIGKILL would orphan QEMU).
            let stopped = Command::new("kill")
                .args(["-TERM", &self.child.id().to_string()])
                .status()
                .is_ok_and(|s| s.success());
            if !stopped {
                self.child.kill().ok();
            }
        }
        self.child.wait().ok();
        // Wakes the reader thread (blocked in a read) with one frame nobody receives.
        let (_, closed) = mpsc::channel();
        drop(std::mem::replace(&mut self.resp_rx, closed));
        self.resp_wake.write_all(&[0u8; RESP_WORDS * 4]).ok();
        if let Some(h) = self.reader.take() {
            h.join().ok();
        }
        std::fs::remove_dir_all(&self.dir).ok();
    }
}
