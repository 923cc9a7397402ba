//! `#[repr(C)]` mirrors of the Crazyflie firmware's stabilizer structs (CRAZYFLIE.md,
//! "Struct layouts"), with their sizes and field offsets asserted at compile time.
//!
//! Enum-valued fields are `u8` (arm-none-eabi-gcc uses 1-byte enums on this target) and
//! C `bool` fields are `u8` too, read as `!= 0`: a Rust `bool` holding any byte other
//! than 0 or 1 would be undefined behaviour, and the C side owns these bytes.
//! `control_t` is mirrored by its force/torque view only (the only mode rfr writes).
//! Cannot: check the C side's layout — the app's C glue repeats the size checks with
//! `_Static_assert` against the firmware's own headers.

use core::mem::{offset_of, size_of};

/// `Axis3f`: three floats.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrAxis3 {
    /// x.
    pub x: f32,
    /// y.
    pub y: f32,
    /// z.
    pub z: f32,
}

/// `attitude_t`: Euler angles (deg) or rates (deg/s), legacy pitch convention.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrAttitude {
    /// Firmware tick or ms of the data.
    pub timestamp: u32,
    /// Roll.
    pub roll: f32,
    /// Pitch (legacy: the negated right-handed pitch about body y, i.e. positive nose up).
    pub pitch: f32,
    /// Yaw.
    pub yaw: f32,
}

/// `quaternion_t`: stored x, y, z, w.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrQuaternion {
    /// x.
    pub x: f32,
    /// y.
    pub y: f32,
    /// z.
    pub z: f32,
    /// w (scalar part).
    pub w: f32,
}

/// `point_t` / `velocity_t` / `acc_t` / `jerk_t` (`struct vec3_s`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrVec3 {
    /// Timestamp.
    pub timestamp: u32,
    /// x.
    pub x: f32,
    /// y.
    pub y: f32,
    /// z.
    pub z: f32,
}

/// `baro_t`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrBaro {
    /// Pressure (mbar).
    pub pressure: f32,
    /// Temperature (°C).
    pub temperature: f32,
    /// Height above sea level (m).
    pub asl: f32,
}

/// `sensorData_t` (56 B).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrSensorData {
    /// Accelerometer (G).
    pub acc: RfrAxis3,
    /// Gyro (deg/s).
    pub gyro: RfrAxis3,
    /// Magnetometer (gauss).
    pub mag: RfrAxis3,
    /// Barometer.
    pub baro: RfrBaro,
    /// µs timestamp of the IMU interrupt.
    pub interrupt_timestamp: u64,
}

/// `setpoint_t.mode`: per axis 0 disable, 1 absolute, 2 velocity.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RfrSetpointMode {
    /// x.
    pub x: u8,
    /// y.
    pub y: u8,
    /// z.
    pub z: u8,
    /// Roll.
    pub roll: u8,
    /// Pitch.
    pub pitch: u8,
    /// Yaw.
    pub yaw: u8,
    /// Quaternion.
    pub quat: u8,
}

impl RfrSetpointMode {
    /// Absolute x, y, z and yaw, the rest disabled: the mode of a full-state setpoint
    /// (position with feed-forward, absolute yaw).
    pub const fn position_yaw() -> Self {
        Self {
            x: MODE_ABS,
            y: MODE_ABS,
            z: MODE_ABS,
            roll: MODE_DISABLE,
            pitch: MODE_DISABLE,
            yaw: MODE_ABS,
            quat: MODE_DISABLE,
        }
    }
}

/// `stab_mode_t` value: axis not controlled.
pub const MODE_DISABLE: u8 = 0;
/// `stab_mode_t` value: absolute (position / angle).
pub const MODE_ABS: u8 = 1;
/// `stab_mode_t` value: velocity (velocity / rate).
pub const MODE_VELOCITY: u8 = 2;

/// `setpoint_t` (128 B).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrSetpoint {
    /// Timestamp.
    pub timestamp: u32,
    /// Attitude (deg, legacy pitch).
    pub attitude: RfrAttitude,
    /// Attitude rate (deg/s, legacy pitch).
    pub attitude_rate: RfrAttitude,
    /// Attitude quaternion (x, y, z, w).
    pub attitude_quaternion: RfrQuaternion,
    /// Thrust in the firmware's legacy unit (0..65535 ≙ 0..4·THRUST_MAX).
    pub thrust: f32,
    /// Position (m).
    pub position: RfrVec3,
    /// Velocity (m/s).
    pub velocity: RfrVec3,
    /// Acceleration (m/s²).
    pub acceleration: RfrVec3,
    /// Jerk (m/s³).
    pub jerk: RfrVec3,
    /// C `bool`: velocity given in the body (yaw) frame.
    pub velocity_body: u8,
    /// Per-axis modes.
    pub mode: RfrSetpointMode,
}

/// `state_t` (80 B).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrState {
    /// Attitude (deg, legacy pitch).
    pub attitude: RfrAttitude,
    /// Attitude quaternion (x, y, z, w), body → world.
    pub attitude_quaternion: RfrQuaternion,
    /// Position (m, world).
    pub position: RfrVec3,
    /// Velocity (m/s, world).
    pub velocity: RfrVec3,
    /// Acceleration (G, world, gravity removed).
    pub acc: RfrVec3,
}

// ANCHOR: rfr_control
/// `control_t` (20 B), force/torque view of its 16-byte union.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrControl {
    /// Collective thrust (N).
    pub thrust_si: f32,
    /// Body torque (N·m).
    pub torque: [f32; 3],
    /// `control_mode_t`: 0 legacy, 1 force/torque, 2 force.
    pub control_mode: u8,
}
// ANCHOR_END: rfr_control

/// `controlModeForceTorque`.
pub const CONTROL_MODE_FORCE_TORQUE: u8 = 1;

/// `flowMeasurement_t` (already in body axes: the deck driver swaps and negates).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrFlow {
    /// Timestamp.
    pub timestamp: u32,
    /// Accumulated raw counts, body x.
    pub dpixelx: f32,
    /// Accumulated raw counts, body y.
    pub dpixely: f32,
    /// Std (raw counts), x.
    pub std_dev_x: f32,
    /// Std (raw counts), y.
    pub std_dev_y: f32,
    /// Accumulation time (s).
    pub dt: f32,
}

/// `tofMeasurement_t`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrTof {
    /// Timestamp.
    pub timestamp: u32,
    /// Range (m).
    pub distance: f32,
    /// Std (m).
    pub std_dev: f32,
}

/// `positionMeasurement_t`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrPosition {
    /// x (m).
    pub x: f32,
    /// y (m).
    pub y: f32,
    /// z (m).
    pub z: f32,
    /// Std (m).
    pub std_dev: f32,
    /// `measurementSource_t`.
    pub source: u8,
}

/// `poseMeasurement_t`: position and attitude, e.g. motion capture's full pose
/// (cflib's `send_extpose`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrPose {
    /// x (m).
    pub x: f32,
    /// y (m).
    pub y: f32,
    /// z (m).
    pub z: f32,
    /// Attitude, body → world (`quaternion_t`: x, y, z, w).
    pub quat: RfrQuaternion,
    /// Std of each position component (m).
    pub std_dev_pos: f32,
    /// Std of each attitude-error component (rad).
    pub std_dev_quat: f32,
}

/// `yawErrorMeasurement_t`: estimated minus true yaw (rad), as the firmware's Kalman
/// filter reads it (`kalmanCoreUpdateWithYawError`: innovation `D2 − yawError`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrYawError {
    /// Timestamp.
    pub timestamp: u32,
    /// Estimated − true yaw (rad).
    pub yaw_error: f32,
    /// Std (rad).
    pub std_dev: f32,
}

/// `heightMeasurement_t`: absolute height (world z, m).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrHeight {
    /// Timestamp.
    pub timestamp: u32,
    /// Height (m).
    pub height: f32,
    /// Std (m).
    pub std_dev: f32,
}

/// The 44-byte payload union of `measurement_t`.
#[repr(C)]
#[derive(Clone, Copy)]
pub union RfrMeasurementData {
    /// `MeasurementTypeFlow`.
    pub flow: RfrFlow,
    /// `MeasurementTypeTOF`.
    pub tof: RfrTof,
    /// `MeasurementTypePosition`.
    pub position: RfrPosition,
    /// `MeasurementTypePose`.
    pub pose: RfrPose,
    /// `MeasurementTypeYawError`.
    pub yaw_error: RfrYawError,
    /// `MeasurementTypeAbsoluteHeight`.
    pub height: RfrHeight,
    /// `MeasurementTypeGyroscope` (deg/s).
    pub gyroscope: RfrAxis3,
    /// `MeasurementTypeAcceleration` (G).
    pub acceleration: RfrAxis3,
    /// Raw words (sets the size of the largest firmware member, TDOA).
    pub raw: [u32; 11],
}

impl core::fmt::Debug for RfrMeasurementData {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("RfrMeasurementData")
    }
}

/// `measurement_t` (48 B): `type` at 0, payload union at 4.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct RfrMeasurement {
    /// `measurementType_t` (see the `MEAS_*` constants).
    pub kind: u8,
    /// Payload, interpreted according to `kind`.
    pub data: RfrMeasurementData,
}

impl RfrMeasurement {
    /// All-zero payload of the given type.
    pub const fn zeroed(kind: u8) -> Self {
        Self {
            kind,
            data: RfrMeasurementData { raw: [0; 11] },
        }
    }
}

/// `MeasurementTypeTDOA` (not used: counted in `est_ign_tdoa`).
pub const MEAS_TDOA: u8 = 0;
/// `MeasurementTypePosition`.
pub const MEAS_POSITION: u8 = 1;
/// `MeasurementTypePose`.
pub const MEAS_POSE: u8 = 2;
/// `MeasurementTypeDistance` (UWB two-way ranging; not used: `est_ign_dist`).
pub const MEAS_DISTANCE: u8 = 3;
/// `MeasurementTypeTOF`.
pub const MEAS_TOF: u8 = 4;
/// `MeasurementTypeAbsoluteHeight`.
pub const MEAS_ABSOLUTE_HEIGHT: u8 = 5;
/// `MeasurementTypeFlow`.
pub const MEAS_FLOW: u8 = 6;
/// `MeasurementTypeYawError`.
pub const MEAS_YAW_ERROR: u8 = 7;
/// `MeasurementTypeSweepAngle` (Lighthouse; not used: `est_ign_sweep`).
pub const MEAS_SWEEP_ANGLE: u8 = 8;
/// `MeasurementTypeGyroscope`.
pub const MEAS_GYROSCOPE: u8 = 9;
/// `MeasurementTypeAcceleration`.
pub const MEAS_ACCELERATION: u8 = 10;
/// `MeasurementTypeBarometer` (not used: `est_ign_baro`).
pub const MEAS_BAROMETER: u8 = 11;

// ------------------------------------------------------- layout checks (CRAZYFLIE.md)
const _: () = {
    assert!(size_of::<RfrAttitude>() == 16);
    assert!(size_of::<RfrQuaternion>() == 16);
    assert!(size_of::<RfrVec3>() == 16);

    assert!(size_of::<RfrControl>() == 20);
    assert!(offset_of!(RfrControl, thrust_si) == 0);
    assert!(offset_of!(RfrControl, torque) == 4);
    assert!(offset_of!(RfrControl, control_mode) == 16);

    assert!(size_of::<RfrSetpoint>() == 128);
    assert!(offset_of!(RfrSetpoint, attitude) == 4);
    assert!(offset_of!(RfrSetpoint, attitude_rate) == 20);
    assert!(offset_of!(RfrSetpoint, attitude_quaternion) == 36);
    assert!(offset_of!(RfrSetpoint, thrust) == 52);
    assert!(offset_of!(RfrSetpoint, position) == 56);
    assert!(offset_of!(RfrSetpoint, velocity) == 72);
    assert!(offset_of!(RfrSetpoint, acceleration) == 88);
    assert!(offset_of!(RfrSetpoint, jerk) == 104);
    assert!(offset_of!(RfrSetpoint, velocity_body) == 120);
    assert!(offset_of!(RfrSetpoint, mode) == 121);
    assert!(size_of::<RfrSetpointMode>() == 7);

    assert!(size_of::<RfrSensorData>() == 56);
    assert!(offset_of!(RfrSensorData, acc) == 0);
    assert!(offset_of!(RfrSensorData, gyro) == 12);
    assert!(offset_of!(RfrSensorData, mag) == 24);
    assert!(offset_of!(RfrSensorData, baro) == 36);
    assert!(offset_of!(RfrSensorData, interrupt_timestamp) == 48);

    assert!(size_of::<RfrState>() == 80);
    assert!(offset_of!(RfrState, attitude) == 0);
    assert!(offset_of!(RfrState, attitude_quaternion) == 16);
    assert!(offset_of!(RfrState, position) == 32);
    assert!(offset_of!(RfrState, velocity) == 48);
    assert!(offset_of!(RfrState, acc) == 64);

    assert!(size_of::<RfrMeasurement>() == 48);
    assert!(offset_of!(RfrMeasurement, kind) == 0);
    assert!(offset_of!(RfrMeasurement, data) == 4);
    assert!(offset_of!(RfrFlow, dpixelx) == 4);
    assert!(offset_of!(RfrFlow, dt) == 20);
    assert!(offset_of!(RfrTof, distance) == 4);
    assert!(offset_of!(RfrTof, std_dev) == 8);
    assert!(offset_of!(RfrPosition, std_dev) == 12);
    assert!(offset_of!(RfrPosition, source) == 16);
    assert!(size_of::<RfrPose>() == 36);
    assert!(offset_of!(RfrPose, quat) == 12);
    assert!(offset_of!(RfrPose, std_dev_pos) == 28);
    assert!(offset_of!(RfrPose, std_dev_quat) == 32);
    assert!(offset_of!(RfrYawError, yaw_error) == 4);
    assert!(offset_of!(RfrYawError, std_dev) == 8);
    assert!(offset_of!(RfrHeight, height) == 4);
    assert!(offset_of!(RfrHeight, std_dev) == 8);
};
