//! Frames of the software-in-the-loop link between the host simulator and the STM32F405
//! image (`firmware/stm32f405`, binary `sil`): fixed-size arrays of little-endian 32-bit
//! words, every ABI field written in declaration order (`f32` as its bits, `u8` widened),
//! so a frame means the same on the host and on the target whatever the struct padding.
//!
//! A session is one [`MAGIC_INIT`](crate::sil::MAGIC_INIT) request (the parameter block
//! and the launch pose), then one [`MAGIC_TICK`](crate::sil::MAGIC_TICK) request per 1 kHz
//! stabilizer tick (the tick's queue entries, the IMU sample for `sensorData_t`, the
//! setpoint); each request gets one response ([`MAGIC_RESP`](crate::sil::MAGIC_RESP)) with
//! the state estimate, the controller's command, the mixer's PWM and the counters.
//! A [`MAGIC_FAULT`](crate::sil::MAGIC_FAULT) request, sent by tests in place of a tick,
//! makes the guest panic, hang or answer garbage at that tick.
//! Cannot: carry more than [`QUEUE`](crate::sil::QUEUE) queue entries per tick.

use crate::abi::*;
use crate::app::{RfrLog, RfrParams};

/// First word of the init request.
pub const MAGIC_INIT: u32 = 0x5249_4e49;
/// First word of a tick request.
pub const MAGIC_TICK: u32 = 0x5249_4b54;
/// First word of a fault request (tests only: the guest misbehaves on purpose).
pub const MAGIC_FAULT: u32 = 0x5249_4654;
/// First word of a response.
pub const MAGIC_RESP: u32 = 0x5249_5352;
/// First word of a planner request (images built with the on-board planner).
pub const MAGIC_PLAN: u32 = 0x5249_504c;
/// Planner request: plan the gates mission on board; later ticks take their setpoint
/// from it (the request's setpoint is then ignored).
pub const PLAN_START: u32 = 0;
/// Planner request: announce a gate's measured centre, then run the planner task once.
pub const PLAN_GATE: u32 = 1;
/// Queue entries per tick request.
pub const QUEUE: usize = 4;
/// Words of one queue entry: the type, then the payload union's 11 words.
pub const MEAS_WORDS: usize = 12;
/// Words of an encoded `setpoint_t`.
pub const SETPOINT_WORDS: usize = 38;
/// Words of an encoded `RfrParams`.
pub const PARAMS_WORDS: usize = 17;
/// Words of a request frame (init or tick).
pub const REQ_WORDS: usize = 3 + QUEUE * MEAS_WORDS + 6 + SETPOINT_WORDS;
/// Words of a response frame.
pub const RESP_WORDS: usize = 3 + 20 + 5 + 4 + 3 + 3;

/// Fault request: the guest panics.
pub const FAULT_PANIC: u32 = 1;
/// Fault request: the guest stops answering (spins).
pub const FAULT_HANG: u32 = 2;
/// Fault request: the guest answers with a frame of the wrong magic.
pub const FAULT_MALFORMED: u32 = 3;

/// Response status: the request was applied.
pub const STATUS_OK: u32 = 0;
/// Response status: the init or test hooks failed.
pub const STATUS_INIT_FAILED: u32 = 1;
/// Response status: the parameter block was refused.
pub const STATUS_PARAMS_REFUSED: u32 = 2;
/// Response status: the launch pose was refused.
pub const STATUS_POSE_REFUSED: u32 = 3;
/// Response status: the request was malformed (magic, entry count, order).
pub const STATUS_BAD_REQUEST: u32 = 4;

/// Response status: the planner request was refused (no on-board planner in the image,
/// planning failed, or the announcement came too late to re-plan).
pub const STATUS_PLAN_REFUSED: u32 = 5;

/// Sequential writer of words.
struct W<'a> {
    buf: &'a mut [u32],
    at: usize,
}

impl W<'_> {
    fn u(&mut self, v: u32) {
        if let Some(w) = self.buf.get_mut(self.at) {
            *w = v;
        }
        self.at += 1;
    }
    fn f(&mut self, v: f32) {
        self.u(v.to_bits());
    }
    fn att(&mut self, a: &RfrAttitude) {
        self.u(a.timestamp);
        self.f(a.roll);
        self.f(a.pitch);
        self.f(a.yaw);
    }
    fn quat(&mut self, q: &RfrQuaternion) {
        self.f(q.x);
        self.f(q.y);
        self.f(q.z);
        self.f(q.w);
    }
    fn vec(&mut self, v: &RfrVec3) {
        self.u(v.timestamp);
        self.f(v.x);
        self.f(v.y);
        self.f(v.z);
    }
}

/// Sequential reader of words (zeros past the end).
struct R<'a> {
    buf: &'a [u32],
    at: usize,
}

impl R<'_> {
    fn u(&mut self) -> u32 {
        let v = self.buf.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        v
    }
    fn f(&mut self) -> f32 {
        f32::from_bits(self.u())
    }
    fn b(&mut self) -> u8 {
        self.u() as u8
    }
    fn att(&mut self) -> RfrAttitude {
        RfrAttitude {
            timestamp: self.u(),
            roll: self.f(),
            pitch: self.f(),
            yaw: self.f(),
        }
    }
    fn quat(&mut self) -> RfrQuaternion {
        RfrQuaternion {
            x: self.f(),
            y: self.f(),
            z: self.f(),
            w: self.f(),
        }
    }
    fn vec(&mut self) -> RfrVec3 {
        RfrVec3 {
            timestamp: self.u(),
            x: self.f(),
            y: self.f(),
            z: self.f(),
        }
    }
}

fn put_meas(w: &mut W<'_>, m: &RfrMeasurement) {
    w.u(u32::from(m.kind));
    // SAFETY: every constructor of `RfrMeasurement` initialises all 11 payload words
    // (`zeroed`, then one variant written over them), and `raw` has no invalid values.
    let raw = unsafe { m.data.raw };
    for v in raw {
        w.u(v);
    }
}

fn get_meas(r: &mut R<'_>) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(r.b());
    let mut raw = [0u32; 11];
    for v in &mut raw {
        *v = r.u();
    }
    m.data.raw = raw;
    m
}

fn put_params(w: &mut W<'_>, p: &RfrParams) {
    for v in p.gains() {
        w.f(v);
    }
    for v in [p.mass, p.est_acc_xy, p.est_acc_z, p.est_gyro] {
        w.f(v);
    }
    w.u(u32::from(p.est_reset));
}

fn get_params(r: &mut R<'_>) -> RfrParams {
    RfrParams {
        kp_xy: r.f(),
        kp_z: r.f(),
        kd_xy: r.f(),
        kd_z: r.f(),
        ki_xy: r.f(),
        ki_z: r.f(),
        kr_xy: r.f(),
        kr_z: r.f(),
        kw_xy: r.f(),
        kw_z: r.f(),
        ki_att_xy: r.f(),
        ki_att_z: r.f(),
        mass: r.f(),
        est_acc_xy: r.f(),
        est_acc_z: r.f(),
        est_gyro: r.f(),
        est_reset: r.b(),
    }
}

fn put_setpoint(w: &mut W<'_>, s: &RfrSetpoint) {
    w.u(s.timestamp);
    w.att(&s.attitude);
    w.att(&s.attitude_rate);
    w.quat(&s.attitude_quaternion);
    w.f(s.thrust);
    w.vec(&s.position);
    w.vec(&s.velocity);
    w.vec(&s.acceleration);
    w.vec(&s.jerk);
    w.u(u32::from(s.velocity_body));
    let m = &s.mode;
    for v in [m.x, m.y, m.z, m.roll, m.pitch, m.yaw, m.quat] {
        w.u(u32::from(v));
    }
}

fn get_setpoint(r: &mut R<'_>) -> RfrSetpoint {
    RfrSetpoint {
        timestamp: r.u(),
        attitude: r.att(),
        attitude_rate: r.att(),
        attitude_quaternion: r.quat(),
        thrust: r.f(),
        position: r.vec(),
        velocity: r.vec(),
        acceleration: r.vec(),
        jerk: r.vec(),
        velocity_body: r.b(),
        mode: RfrSetpointMode {
            x: r.b(),
            y: r.b(),
            z: r.b(),
            roll: r.b(),
            pitch: r.b(),
            yaw: r.b(),
            quat: r.b(),
        },
    }
}

/// A decoded request.
#[derive(Clone, Copy, Debug)]
// One request at a time, on the stack; no heap to box the tick variant into.
#[allow(clippy::large_enum_variant)]
pub enum Request {
    /// Start of a session: the parameter block written after `rfr_estimator_init`, and
    /// the launch pose pushed before the first tick.
    Init {
        /// `rfr_params` to write.
        params: RfrParams,
        /// The launch pose queue entry.
        pose: RfrMeasurement,
    },
    /// One stabilizer tick.
    Tick(TickRequest),
    /// In place of a tick: misbehave as `kind` (one of the `FAULT_*` values), so tests
    /// can check how the host ends a flight on a bad guest.
    Fault {
        /// The tick the request stands for.
        tick: u32,
        /// What to do.
        kind: u32,
    },
    /// The on-board planner, after the tick `tick`.
    Plan(PlanRequest),
}

/// A planner request ([`PLAN_START`] or [`PLAN_GATE`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanRequest {
    /// The last tick applied before this request.
    pub tick: u32,
    /// [`PLAN_START`] or [`PLAN_GATE`].
    pub op: u32,
    /// Gate index (0 …) of [`PLAN_GATE`].
    pub gate: u32,
    /// Measured gate centre \[m\] of [`PLAN_GATE`].
    pub position: [f32; 3],
}

/// The inputs of one stabilizer tick.
#[derive(Clone, Copy, Debug)]
pub struct TickRequest {
    /// Stabilizer tick.
    pub tick: u32,
    /// Number of valid entries in `queue`.
    pub n: usize,
    /// Queue entries, in enqueue order.
    pub queue: [RfrMeasurement; QUEUE],
    /// Gyro (deg/s) and accelerometer (G) of `sensorData_t`, x y z.
    pub gyro_acc: [f32; 6],
    /// The setpoint of this tick.
    pub setpoint: RfrSetpoint,
}

/// The outputs of one request.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Response {
    /// The request's tick (0 for init).
    pub tick: u32,
    /// One of the `STATUS_*` values.
    pub status: u32,
    /// The estimator's `state_t` after the tick.
    pub state: RfrState,
    /// The controller's `control_t` after the tick.
    pub control: RfrControl,
    /// The mixer's PWM of `control` (on controller ticks).
    pub pwm: [u16; 4],
    /// The mixer clamped or shifted the request.
    pub saturated: bool,
    /// All four motor forces were finite.
    pub finite: bool,
    /// `ctrl_faults`, `est_gated`, `est_rejected` of `rfr_log`.
    pub counters: [u32; 3],
    /// Deepest stack use below the request loop's frame so far (bytes; 0 unmeasured).
    pub stack: u32,
}

impl Response {
    /// The counters of `log` (as [`Response::counters`]).
    pub fn counters_of(log: &RfrLog) -> [u32; 3] {
        [log.ctrl_faults, log.est_gated, log.est_rejected]
    }
}

/// Encodes an init request.
pub fn encode_init(params: &RfrParams, pose: &RfrMeasurement) -> [u32; REQ_WORDS] {
    let mut buf = [0; REQ_WORDS];
    let mut w = W {
        buf: &mut buf,
        at: 0,
    };
    w.u(MAGIC_INIT);
    w.u(0);
    w.u(1);
    put_meas(&mut w, pose);
    put_params(&mut w, params);
    buf
}

/// Encodes a tick request; entries past [`QUEUE`] are dropped.
pub fn encode_tick(
    tick: u32,
    queue: &[RfrMeasurement],
    gyro_acc: [f32; 6],
    setpoint: &RfrSetpoint,
) -> [u32; REQ_WORDS] {
    let mut buf = [0; REQ_WORDS];
    let mut w = W {
        buf: &mut buf,
        at: 0,
    };
    let n = queue.len().min(QUEUE);
    w.u(MAGIC_TICK);
    w.u(tick);
    w.u(n as u32);
    for i in 0..QUEUE {
        put_meas(&mut w, queue.get(i).unwrap_or(&RfrMeasurement::zeroed(0)));
    }
    for v in gyro_acc {
        w.f(v);
    }
    put_setpoint(&mut w, setpoint);
    buf
}

/// Encodes a fault request standing for `tick`.
pub fn encode_fault(tick: u32, kind: u32) -> [u32; REQ_WORDS] {
    let mut buf = [0; REQ_WORDS];
    buf[0] = MAGIC_FAULT;
    buf[1] = tick;
    buf[2] = kind;
    buf
}

/// Encodes a planner request.
pub fn encode_plan(p: &PlanRequest) -> [u32; REQ_WORDS] {
    let mut buf = [0; REQ_WORDS];
    let mut w = W {
        buf: &mut buf,
        at: 0,
    };
    w.u(MAGIC_PLAN);
    w.u(p.tick);
    w.u(p.op);
    w.u(p.gate);
    for v in p.position {
        w.f(v);
    }
    buf
}

/// Decodes a request; `None` when the magic or the entry count is wrong.
pub fn decode_request(buf: &[u32; REQ_WORDS]) -> Option<Request> {
    let mut r = R { buf, at: 0 };
    let magic = r.u();
    let tick = r.u();
    let n = r.u() as usize;
    match magic {
        MAGIC_INIT if n == 1 => {
            let pose = get_meas(&mut r);
            let params = get_params(&mut r);
            Some(Request::Init { params, pose })
        }
        MAGIC_TICK if n <= QUEUE => {
            let mut queue = [RfrMeasurement::zeroed(0); QUEUE];
            for m in &mut queue {
                *m = get_meas(&mut r);
            }
            let mut gyro_acc = [0.0; 6];
            for v in &mut gyro_acc {
                *v = r.f();
            }
            Some(Request::Tick(TickRequest {
                tick,
                n,
                queue,
                gyro_acc,
                setpoint: get_setpoint(&mut r),
            }))
        }
        MAGIC_FAULT => Some(Request::Fault {
            tick,
            kind: n as u32,
        }),
        MAGIC_PLAN if n == PLAN_START as usize || n == PLAN_GATE as usize => {
            let gate = r.u();
            Some(Request::Plan(PlanRequest {
                tick,
                op: n as u32,
                gate,
                position: [r.f(), r.f(), r.f()],
            }))
        }
        _ => None,
    }
}

/// Encodes a response.
pub fn encode_response(resp: &Response) -> [u32; RESP_WORDS] {
    let mut buf = [0; RESP_WORDS];
    let mut w = W {
        buf: &mut buf,
        at: 0,
    };
    w.u(MAGIC_RESP);
    w.u(resp.tick);
    w.u(resp.status);
    let s = &resp.state;
    w.att(&s.attitude);
    w.quat(&s.attitude_quaternion);
    w.vec(&s.position);
    w.vec(&s.velocity);
    w.vec(&s.acc);
    let c = &resp.control;
    w.f(c.thrust_si);
    for v in c.torque {
        w.f(v);
    }
    w.u(u32::from(c.control_mode));
    for v in resp.pwm {
        w.u(u32::from(v));
    }
    w.u(u32::from(resp.saturated));
    w.u(u32::from(resp.finite));
    w.u(resp.stack);
    for v in resp.counters {
        w.u(v);
    }
    buf
}

/// Decodes a response; `None` when the magic is wrong.
pub fn decode_response(buf: &[u32; RESP_WORDS]) -> Option<Response> {
    let mut r = R { buf, at: 0 };
    if r.u() != MAGIC_RESP {
        return None;
    }
    let tick = r.u();
    let status = r.u();
    let state = RfrState {
        attitude: r.att(),
        attitude_quaternion: r.quat(),
        position: r.vec(),
        velocity: r.vec(),
        acc: r.vec(),
    };
    let control = RfrControl {
        thrust_si: r.f(),
        torque: [r.f(), r.f(), r.f()],
        control_mode: r.b(),
    };
    let pwm = [r.u() as u16, r.u() as u16, r.u() as u16, r.u() as u16];
    let saturated = r.u() != 0;
    let finite = r.u() != 0;
    let stack = r.u();
    Some(Response {
        tick,
        status,
        state,
        control,
        pwm,
        saturated,
        finite,
        counters: [r.u(), r.u(), r.u()],
        stack,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip() {
        let sp = RfrSetpoint {
            timestamp: 7,
            thrust: 1.5,
            velocity_body: 1,
            mode: RfrSetpointMode {
                x: MODE_ABS,
                quat: MODE_VELOCITY,
                ..RfrSetpointMode::default()
            },
            ..RfrSetpoint::default()
        };
        let mut tof = RfrMeasurement::zeroed(MEAS_TOF);
        tof.data.tof = RfrTof {
            timestamp: 7,
            distance: 0.5,
            std_dev: 0.01,
        };
        let buf = encode_tick(7, &[tof], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &sp);
        let Some(Request::Tick(t)) = decode_request(&buf) else {
            panic!("not a tick")
        };
        assert_eq!((t.tick, t.n, t.setpoint), (7, 1, sp));
        assert_eq!(t.queue[0].kind, MEAS_TOF);
        assert_eq!(unsafe { t.queue[0].data.tof.distance }, 0.5);
        assert_eq!(t.gyro_acc[5], 6.0);

        let resp = Response {
            tick: 7,
            status: STATUS_OK,
            pwm: [1, 2, 3, 65535],
            saturated: true,
            finite: true,
            counters: [4, 5, 6],
            stack: 1234,
            control: RfrControl {
                thrust_si: 0.3,
                torque: [1e-3, -2e-3, 3e-4],
                control_mode: CONTROL_MODE_FORCE_TORQUE,
            },
            ..Response::default()
        };
        assert_eq!(decode_response(&encode_response(&resp)), Some(resp));
        match decode_request(&encode_fault(9, FAULT_HANG)) {
            Some(Request::Fault { tick: 9, kind }) => assert_eq!(kind, FAULT_HANG),
            r => panic!("{r:?}"),
        }
        let plan = PlanRequest {
            tick: 9,
            op: PLAN_GATE,
            gate: 1,
            position: [2.0, -0.3, 1.05],
        };
        let Some(Request::Plan(back)) = decode_request(&encode_plan(&plan)) else {
            panic!("not a plan request")
        };
        assert_eq!(back, plan);
        let mut bad_plan = encode_plan(&plan);
        bad_plan[2] = 7;
        assert!(decode_request(&bad_plan).is_none());

        let mut bad = encode_response(&resp);
        bad[0] ^= 1;
        assert_eq!(decode_response(&bad), None);
    }
}
