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
//! answers with a malformed frame ends the flight with an error naming the tick
//! ([`SilOptions::fault`] asks the real image for each of these at a chosen tick).
//!
//! Cost while flying: with [`SilOptions::count`] QEMU runs the benchmark harness's
//! instruction-counting plugin (`scripts/bench-target/insncount.c`, compiled with `cc`
//! into the link's directory) on the image's tick markers; [`SilFlightCode::finish`]
//! reads one count per tick (and per mixer call) once QEMU has exited, and returns them
//! with the stack high-water mark ([`SilReport`]). The plugin only observes: the guest's
//! results are the same with and without it. Unix only (named pipes). Cannot: the MEKF's
//! covariance (no NEES), other estimators, counts before the flight has ended.

use crate::firmware_abi::{
    self, axis, flight_params, lab_queue, launch_pose, queue, refused, setpoint, OnBoardPlanning,
    QUEUE,
};
use crate::flight::{EstimatorKind, FlightConfig};
use crate::flight_code::{Actuation, FlightCode, FlightCodeStats, Readings};
use anyhow::{bail, Context, Result};
use firmware::abi::RfrAxis3;
use firmware::sil::{self, Response, RESP_WORDS};
use sim::QuadrotorState;
use std::fs::File;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// A misbehaviour asked of the guest (tests of the host's error path).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SilFault {
    /// The guest panics (exits with status 1).
    Panic,
    /// The guest stops answering.
    Hang,
    /// The guest answers with a frame of the wrong magic.
    Malformed,
}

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
    /// Count the instructions of every tick (QEMU plugin, built with `cc`).
    pub count: bool,
    /// Instead of this tick's request, ask the guest for this fault.
    pub fault: Option<(u32, SilFault)>,
}

/// Build command of the SIL image, for error messages.
pub const BUILD_HINT: &str =
    "(cd firmware/stm32f405 && cargo build --release --bin sil --features replan), or set RFR_SIL_IMAGE";

impl SilOptions {
    /// The image at `RFR_SIL_IMAGE`, else the release build of this checkout; the tick
    /// timeout from `RFR_SIL_TICK_TIMEOUT` (seconds, default 10), the run's bound from
    /// `RFR_SIL_TIMEOUT` (seconds, default 1800), the emulator from `RFR_SIL_QEMU`
    /// (default `qemu-system-arm`); instruction counting on unless `RFR_SIL_COUNT=0`.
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
            count: std::env::var("RFR_SIL_COUNT").map_or(true, |v| v != "0"),
            fault: None,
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
    fault: Option<(u32, SilFault)>,
    /// The plugin's output file, when counting.
    counts: Option<PathBuf>,
    /// Ticks answered, in order (one counted region each, then one for the mixer on
    /// controller ticks).
    ticks: Vec<u32>,
    planning: Option<OnBoardPlanning>,
}

/// Instructions of one kind of counted call over a flight.
#[derive(Clone, Debug, PartialEq)]
pub struct CallCounts {
    /// `(tick, instructions)` of every call, in flight order.
    pub calls: Vec<(u32, u64)>,
}

impl CallCounts {
    /// Mean instructions per call (0 without calls).
    pub fn mean(&self) -> f64 {
        if self.calls.is_empty() {
            return 0.0;
        }
        self.calls.iter().map(|c| c.1 as f64).sum::<f64>() / self.calls.len() as f64
    }

    /// The `q`-quantile (0..=1, nearest rank) of the instructions per call.
    pub fn quantile(&self, q: f64) -> u64 {
        let mut v: Vec<u64> = self.calls.iter().map(|c| c.1).collect();
        v.sort_unstable();
        if v.is_empty() {
            return 0;
        }
        let rank = (q.clamp(0.0, 1.0) * v.len() as f64).ceil() as usize;
        v[rank.clamp(1, v.len()) - 1]
    }

    /// The heaviest call: `(tick, instructions)`, the first of equals.
    pub fn heaviest(&self) -> (u32, u64) {
        self.calls
            .iter()
            .copied()
            .fold((0, 0), |m, c| if c.1 > m.1 { c } else { m })
    }

    /// The lightest call's instructions.
    pub fn lightest(&self) -> u64 {
        self.calls.iter().map(|c| c.1).min().unwrap_or(0)
    }
}

/// What a SIL flight measured on the guest ([`SilFlightCode::finish`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SilReport {
    /// Deepest stack use below the request loop's frame (bytes; 0 unmeasured).
    pub stack: u32,
    /// Per tick, the flight code (queue entries, estimator step, controller step);
    /// `None` without counting.
    pub tick: Option<CallCounts>,
    /// Per controller tick, the mixer; `None` without counting.
    pub mixer: Option<CallCounts>,
}

impl SilReport {
    /// Summary rows (name, value) for the flight's table.
    pub fn rows(&self) -> Vec<(String, String)> {
        let mut rows = Vec::new();
        if let (Some(t), Some(m)) = (&self.tick, &self.mixer) {
            let (at, max) = t.heaviest();
            rows.push((
                "SIL instructions / tick".to_string(),
                format!(
                    "mean {}, p50 {}, p99 {}, min {}, heaviest {} (tick {at}) over {} ticks",
                    group(t.mean().round() as u64),
                    group(t.quantile(0.5)),
                    group(t.quantile(0.99)),
                    group(t.lightest()),
                    group(max),
                    t.calls.len()
                ),
            ));
            rows.push((
                "SIL instructions / mixer".to_string(),
                format!(
                    "mean {}, heaviest {} over {} calls",
                    group(m.mean().round() as u64),
                    group(m.heaviest().1),
                    m.calls.len()
                ),
            ));
        }
        rows.push((
            "SIL stack high-water".to_string(),
            format!("{} B", self.stack),
        ));
        rows
    }
}

impl SilReport {
    /// Every counted tick as CSV (`tick,tick_instructions,mixer_instructions`, the mixer
    /// column empty on ticks without a controller step); `None` without counting.
    pub fn csv(&self) -> Option<String> {
        let (t, m) = (self.tick.as_ref()?, self.mixer.as_ref()?);
        let mut out = String::from("tick,tick_instructions,mixer_instructions\n");
        let mut mixer = m.calls.iter().peekable();
        for &(tick, n) in &t.calls {
            let mx = mixer.next_if(|c| c.0 == tick).map(|c| c.1.to_string());
            out.push_str(&format!("{tick},{n},{}\n", mx.unwrap_or_default()));
        }
        Some(out)
    }
}

/// `n` with thousands separators (`11,462`).
fn group(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Addresses of the named symbols in a 32-bit little-endian ELF (its `.symtab`).
fn elf_symbols(elf: &[u8], names: &[&str]) -> Result<Vec<u64>> {
    let u16_at = |o: usize| -> Option<usize> {
        Some(u16::from_le_bytes(elf.get(o..o + 2)?.try_into().ok()?) as usize)
    };
    let u32_at = |o: usize| -> Option<usize> {
        Some(u32::from_le_bytes(elf.get(o..o + 4)?.try_into().ok()?) as usize)
    };
    let not_elf = || anyhow::anyhow!("not a 32-bit little-endian ELF");
    if elf.get(..6) != Some(&[0x7f, b'E', b'L', b'F', 1, 1][..]) {
        return Err(not_elf());
    }
    let (shoff, shentsize, shnum) = (
        u32_at(0x20).ok_or_else(not_elf)?,
        u16_at(0x2e).ok_or_else(not_elf)?,
        u16_at(0x30).ok_or_else(not_elf)?,
    );
    let mut found = vec![None; names.len()];
    for i in 0..shnum {
        let sh = shoff + i * shentsize;
        if u32_at(sh + 4) != Some(2) {
            continue; // not SHT_SYMTAB
        }
        let (off, size, link) = (
            u32_at(sh + 0x10).ok_or_else(not_elf)?,
            u32_at(sh + 0x14).ok_or_else(not_elf)?,
            u32_at(sh + 0x18).ok_or_else(not_elf)?,
        );
        let str_off = u32_at(shoff + link * shentsize + 0x10).ok_or_else(not_elf)?;
        for sym in (off..off + size).step_by(16) {
            let name = str_off + u32_at(sym).ok_or_else(not_elf)?;
            let Some(tail) = elf.get(name..) else {
                continue;
            };
            let end = tail.iter().position(|b| *b == 0).unwrap_or(tail.len());
            if let Some(k) = names.iter().position(|n| n.as_bytes() == &tail[..end]) {
                found[k] = u32_at(sym + 4).map(|v| v as u64);
            }
        }
    }
    names
        .iter()
        .zip(found)
        .map(|(n, a)| a.ok_or_else(|| anyhow::anyhow!("symbol {n} not found")))
        .collect()
}

/// The counting plugin's source (the benchmark harness's).
const PLUGIN_C: &str = include_str!("../../scripts/bench-target/insncount.c");

/// Builds the plugin into `dir` and returns QEMU's `-plugin` argument for `image`.
fn plugin_arg(dir: &std::path::Path, image: &std::path::Path) -> Result<(String, PathBuf)> {
    let elf = std::fs::read(image).with_context(|| format!("cannot read {}", image.display()))?;
    let a = elf_symbols(
        &elf,
        &["rfr_bench_begin", "rfr_bench_end", "rfr_bench_flush"],
    )
    .with_context(|| {
        format!(
            "{} has no tick markers to count instructions at (rebuild it with {BUILD_HINT}, \
                 or RFR_SIL_COUNT=0)",
            image.display()
        )
    })?;
    let src = dir.join("insncount.c");
    let so = dir.join("libinsncount.so");
    std::fs::write(&src, PLUGIN_C)?;
    let built = Command::new("cc")
        .args(["-O2", "-shared", "-fPIC", "-o"])
        .arg(&so)
        .arg(&src)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !built {
        bail!(
            "cannot build the instruction-counting plugin with cc (install a C compiler, \
             or set RFR_SIL_COUNT=0 to fly without counting)"
        );
    }
    let out = dir.join("counts");
    if out.to_string_lossy().contains(',') {
        bail!(
            "QEMU's -plugin option cannot name {} (a comma; set TMPDIR elsewhere or \
             RFR_SIL_COUNT=0)",
            out.display()
        );
    }
    Ok((
        format!(
            "{},begin={:#x},end={:#x},flush={:#x},out={}",
            so.display(),
            a[0],
            a[1],
            a[2],
            out.display()
        ),
        out,
    ))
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

        let (plugin, counts) = if opts.count {
            let (arg, out) = plugin_arg(&dir, &image)?;
            (vec!["-plugin".to_string(), arg], Some(out))
        } else {
            (Vec::new(), None)
        };
        let child = Command::new("timeout")
            .arg(format!("{}", opts.run_timeout.as_secs().max(1)))
            .arg(&opts.qemu)
            .args(["-M", "netduinoplus2", "-nographic", "-monitor", "none"])
            .args(["-serial", "none"])
            .args(["-semihosting-config", "enable=on,target=native"])
            .args(&plugin)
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
            fault: opts.fault,
            counts,
            ticks: Vec::new(),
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

    /// Ends the flight: closes the link, waits for QEMU to exit and reads the counts of
    /// every answered tick (with [`SilOptions::count`]) and the stack high-water mark.
    ///
    /// # Errors
    /// QEMU not exiting cleanly within the tick timeout, or counts missing or not one
    /// per counted call.
    pub fn finish(&mut self) -> Result<SilReport> {
        drop(self.req.take());
        let start = Instant::now();
        let status = loop {
            if let Some(s) = self.child.try_wait()? {
                break s;
            }
            if start.elapsed() > self.tick_timeout {
                bail!(
                    "SIL guest did not exit within {:.1} s of the end of the flight",
                    self.tick_timeout.as_secs_f64()
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        if !status.success() {
            let out = self.guest_output();
            bail!("SIL guest ended the flight with {status}: {out}");
        }
        let mut report = SilReport {
            stack: self.stack,
            tick: None,
            mixer: None,
        };
        let Some(path) = &self.counts else {
            return Ok(report);
        };
        let text = std::fs::read_to_string(path).with_context(|| {
            format!("no instruction counts from the plugin ({})", path.display())
        })?;
        if !text.lines().any(|l| l.starts_with("exit ")) {
            bail!("the counting plugin did not close its output (QEMU killed?)");
        }
        let mut regions = text
            .lines()
            .filter_map(|l| l.strip_prefix("r "))
            .map(|v| v.parse::<u64>());
        let (mut tick, mut mixer) = (Vec::new(), Vec::new());
        let mut missing = false;
        for &t in &self.ticks {
            match regions.next() {
                Some(Ok(n)) => tick.push((t, n)),
                _ => missing = true,
            }
            if t % firmware::app::CONTROL_DIVIDER == 0 {
                match regions.next() {
                    Some(Ok(n)) => mixer.push((t, n)),
                    _ => missing = true,
                }
            }
        }
        let extra = regions.count();
        if missing || extra > 0 {
            bail!(
                "the plugin counted {} regions, {} expected for {} ticks",
                tick.len() + mixer.len() + extra,
                self.ticks.len()
                    + self
                        .ticks
                        .iter()
                        .filter(|t| *t % firmware::app::CONTROL_DIVIDER == 0)
                        .count(),
                self.ticks.len()
            );
        }
        report.tick = Some(CallCounts { calls: tick });
        report.mixer = Some(CallCounts { calls: mixer });
        Ok(report)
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
        let req = match self.fault {
            Some((at, f)) if at == tick => sil::encode_fault(
                tick,
                match f {
                    SilFault::Panic => sil::FAULT_PANIC,
                    SilFault::Hang => sil::FAULT_HANG,
                    SilFault::Malformed => sil::FAULT_MALFORMED,
                },
            ),
            _ => sil::encode_tick(
                tick,
                &entries[..n],
                self.sensors,
                &setpoint(reference, tick),
            ),
        };
        let resp = self.exchange(&to_bytes(&req), tick, "a tick")?;
        self.ticks.push(tick);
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
        Some(firmware_abi::actuation(
            &resp.state,
            &resp.control,
            resp.pwm,
            resp.saturated,
            resp.finite,
        ))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn call_counts_summaries() {
        let c = CallCounts {
            calls: vec![(1, 10), (2, 40), (3, 20), (4, 40), (5, 30)],
        };
        assert_eq!(c.mean(), 28.0);
        assert_eq!(
            (c.quantile(0.5), c.quantile(0.99), c.quantile(0.0)),
            (30, 40, 10)
        );
        assert_eq!((c.heaviest(), c.lightest()), ((2, 40), 10));
        let none = CallCounts { calls: Vec::new() };
        assert_eq!(
            (none.mean(), none.quantile(0.5), none.heaviest()),
            (0.0, 0, (0, 0))
        );
        assert_eq!(
            [0, 999, 1000, 11462, 1234567].map(group),
            ["0", "999", "1,000", "11,462", "1,234,567"]
        );
    }

    #[test]
    fn report_csv_pairs_the_mixer_with_its_tick() {
        let r = SilReport {
            stack: 8,
            tick: Some(CallCounts {
                calls: vec![(1, 100), (2, 200), (3, 300)],
            }),
            mixer: Some(CallCounts {
                calls: vec![(2, 50)],
            }),
        };
        assert_eq!(
            r.csv().unwrap(),
            "tick,tick_instructions,mixer_instructions\n1,100,\n2,200,50\n3,300,\n"
        );
        assert_eq!(r.rows().len(), 3);
        let unmeasured = SilReport {
            tick: None,
            mixer: None,
            ..r
        };
        assert_eq!(unmeasured.csv(), None);
        assert_eq!(unmeasured.rows().len(), 1);
    }

    #[test]
    fn elf_symbols_refuses_what_is_not_an_elf() {
        assert!(elf_symbols(b"not an ELF", &["x"]).is_err());
        // A header with no sections: every symbol missing.
        let mut h = vec![0u8; 52];
        h[..6].copy_from_slice(&[0x7f, b'E', b'L', b'F', 1, 1]);
        let e = elf_symbols(&h, &["rfr_bench_begin"]).unwrap_err();
        assert!(format!("{e}").contains("rfr_bench_begin"), "{e}");
    }
}
