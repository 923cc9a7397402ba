//! Controller glue: the controller's static, setpoint conversion, parameters applied
//! per run, the command and its log.

use super::*;

pub(super) struct Ctrl {
    lee: LeeController<f32>,
    mixer: Mixer<f32>,
    applied: RfrParams,
    cmd: Command<f32>,
    last_run: Option<u32>,
}

/// The controller's static: `(initialised, controller)`. Uninitialised bytes and a
/// `false` flag, so the static sits in `.bss` (an `Option<Ctrl>` would be in `.data`:
/// its `None` is a niche value, and its ≈300 B would cost flash).
pub(super) struct CtrlSlot {
    pub(super) ready: bool,
    ctrl: MaybeUninit<Ctrl>,
}

impl CtrlSlot {
    fn get(&mut self) -> Option<&mut Ctrl> {
        // SAFETY: `ready` is set only after `ctrl` was written (`set`).
        self.ready.then(|| unsafe { self.ctrl.assume_init_mut() })
    }

    fn set(&mut self, c: Ctrl) {
        self.ctrl.write(c);
        self.ready = true;
    }
}

pub(super) static CONTROLLER: StabilizerCell<CtrlSlot> = StabilizerCell::new(CtrlSlot {
    ready: false,
    ctrl: MaybeUninit::uninit(),
});

/// `controllerOutOfTreeInit`: a fresh controller with the current parameters (the
/// firmware defaults on the first call).
pub fn controller_init() {
    ensure_params();
    let p = params();
    let base = LeeGains::tuned();
    let (gains, mass) = gains_from(&p, &base).unwrap_or_else(|| {
        update_log(|l| l.param_rejects = l.param_rejects.saturating_add(1));
        (base, Params::<f32>::default().mass)
    });
    let lee = LeeController::new(gains, Params::crazyflie(mass), Config::default());
    CONTROLLER.with(|c| {
        c.set(Ctrl {
            lee,
            mixer: Mixer::crazyflie(),
            applied: p,
            cmd: Command::zero(),
            last_run: None,
        })
    });
}

/// `controllerOutOfTreeTest`: initialised.
pub fn controller_test() -> bool {
    CONTROLLER.with(|c| c.ready)
}

pub(super) fn write_command(control: &mut RfrControl, cmd: &Command<f32>) {
    control.thrust_si = cmd.thrust;
    control.torque = [cmd.torque[0], cmd.torque[1], cmd.torque[2]];
    control.control_mode = CONTROL_MODE_FORCE_TORQUE;
}

/// Inputs missing (null pointer on the C side): zero thrust, counted.
pub fn controller_missing_input(control: &mut RfrControl) {
    CONTROLLER.with(|c| {
        if let Some(c) = c.get() {
            c.cmd = Command::zero();
        }
    });
    update_log(|l| l.ctrl_faults = l.ctrl_faults.saturating_add(1));
    write_command(control, &Command::zero());
}

pub(super) fn axis(v: &RfrVec3) -> Vector3<f32> {
    Vector3::new(v.x, v.y, v.z)
}

/// `setpoint_t` → what the Lee controller tracks; `None` when nothing is commanded.
/// Angles are wrapped to [−π, π] ([`convert::angle_rad`]).
#[inline(never)]
pub(super) fn setpoint(
    sp: &RfrSetpoint,
    st: &VehicleState<f32>,
    yaw_now: f32,
) -> Option<Setpoint<f32>> {
    let m = &sp.mode;
    let modes = [m.x, m.y, m.z];
    if modes.iter().any(|&k| k == MODE_ABS || k == MODE_VELOCITY) {
        let mut vel = axis(&sp.velocity);
        if sp.velocity_body != 0 {
            let (s, c) = linalg::Real::sin_cos(yaw_now);
            vel = Vector3::new(c * vel[0] - s * vel[1], s * vel[0] + c * vel[1], vel[2]);
        }
        let pos_sp = axis(&sp.position);
        let mut r = Reference {
            acceleration: axis(&sp.acceleration),
            jerk: axis(&sp.jerk),
            ..Reference::default()
        };
        for i in 0..3 {
            let (p, v) = match modes[i] {
                MODE_ABS => (pos_sp[i], vel[i]),
                // Velocity mode: no position error on this axis.
                MODE_VELOCITY => (st.position[i], vel[i]),
                _ => (st.position[i], st.velocity[i]),
            };
            r.position[i] = p;
            r.velocity[i] = v;
        }
        r.yaw = match m.yaw {
            MODE_ABS => convert::angle_rad(sp.attitude.yaw),
            _ => yaw_now,
        };
        if m.yaw == MODE_VELOCITY {
            r.yaw_rate = convert::rad(sp.attitude_rate.yaw);
        }
        return Some(Setpoint::Position(r));
    }
    let thrust = convert::thrust_from_legacy(sp.thrust);
    if m.quat == MODE_ABS || m.roll == MODE_ABS || m.pitch == MODE_ABS {
        let attitude = if m.quat == MODE_ABS {
            convert::quat_from_abi(&sp.attitude_quaternion)
        } else {
            convert::quat_from_legacy_euler_deg(&sp.attitude)
        };
        return Some(Setpoint::Attitude(AttitudeSetpoint {
            attitude,
            thrust,
            ..AttitudeSetpoint::default()
        }));
    }
    if m.roll == MODE_VELOCITY || m.pitch == MODE_VELOCITY || m.yaw == MODE_VELOCITY {
        return Some(Setpoint::Rate(RateSetpoint {
            angular_velocity: convert::rate_from_legacy_deg_s(&sp.attitude_rate),
            thrust,
        }));
    }
    None
}

/// `controllerOutOfTree`: see the module docs for rates and bad input.
///
/// The work is split into `#[inline(never)]` pieces (parameters, the Lee step, the
/// logs) so that their frames sit side by side on the stack instead of adding up in one
/// function: the peak is this function's small frame plus the deepest piece.
pub fn controller_step(
    control: &mut RfrControl,
    sp: &RfrSetpoint,
    sensors: &RfrSensorData,
    state: &RfrState,
    tick: u32,
) {
    let cmd = CONTROLLER.with(|c| {
        let c = c.get()?;
        if tick % CONTROL_DIVIDER == 0 {
            controller_run(c, sp, sensors, state, tick);
        }
        Some(c.cmd)
    });
    write_command(control, &cmd.unwrap_or_else(Command::zero));
}

#[inline(never)]
pub(super) fn controller_run(
    c: &mut Ctrl,
    sp: &RfrSetpoint,
    sensors: &RfrSensorData,
    state: &RfrState,
    tick: u32,
) {
    apply_params(c);
    if c.last_run.is_none_or(|t| tick.wrapping_sub(t) > GAP_TICKS) {
        c.lee.reset();
    }
    c.last_run = Some(tick);
    let before = c.lee.fault_count();
    let q = convert::quat_from_abi(&state.attitude_quaternion);
    let st = VehicleState {
        position: axis(&state.position),
        velocity: axis(&state.velocity),
        attitude: q,
        angular_velocity: convert::gyro(&sensors.gyro),
    };
    // The conversion (with its sin/cos) and the Lee step run one after the other, each
    // in its own frame.
    c.cmd = match setpoint(sp, &st, current_yaw(&q)) {
        Some(s) => lee_command(&mut c.lee, &st, &s),
        None => {
            c.lee.reset();
            Command::zero()
        }
    };
    let faults = c.lee.fault_count().saturating_sub(before);
    log_command(&c.mixer, &c.cmd, faults);
}

/// Applies changed parameters (validated; rejected sets are counted and not applied).
#[inline(never)]
pub(super) fn apply_params(c: &mut Ctrl) {
    let p = params();
    if p != c.applied {
        match gains_from(&p, &c.lee.gains) {
            Some((g, mass)) => {
                c.lee.gains = g;
                c.lee.params.mass = mass;
            }
            None => update_log(|l| l.param_rejects = l.param_rejects.saturating_add(1)),
        }
        c.applied = p;
    }
}

/// One Lee step.
#[inline(never)]
pub(super) fn lee_command(
    lee: &mut LeeController<f32>,
    st: &VehicleState<f32>,
    sp: &Setpoint<f32>,
) -> Command<f32> {
    lee.step(st, sp, CONTROL_DT).command
}

/// Yaw (rad) of the state's attitude; 0 for a zero or non-finite quaternion.
#[inline(never)]
pub(super) fn current_yaw(q: &Quaternion<f32>) -> f32 {
    q.try_normalize().map_or(0.0, |q| q.to_euler().2)
}

#[inline(never)]
pub(super) fn log_command(mixer: &Mixer<f32>, cmd: &Command<f32>, faults: u32) {
    let m = convert::motor_forces(mixer, cmd.thrust, &cmd.torque);
    update_log(|l| {
        l.thrust = cmd.thrust;
        l.torque_x = cmd.torque[0];
        l.torque_y = cmd.torque[1];
        l.torque_z = cmd.torque[2];
        [l.m1, l.m2, l.m3, l.m4] = m;
        l.ctrl_runs = l.ctrl_runs.saturating_add(1);
        l.ctrl_faults = l.ctrl_faults.saturating_add(faults);
    });
}
