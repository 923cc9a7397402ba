/* Stand-in for the Crazyflie firmware's stabilizer_types.h, written from the layouts in
 * the design notes (CRAZYFLIE.md) with the firmware's enum types, so that gcc (1-byte
 * enums on arm-none-eabi) lays them out independently of the Rust mirrors. Only what the
 * glue uses, and only for the C test program, which runs under QEMU where the real
 * firmware cannot: the glue's _Static_asserts are checked against the real headers by
 * the real-firmware build (firmware/fw-check, CI step fw-real). */
#pragma once
#include <stdbool.h>
#include <stdint.h>

typedef union {
  struct { float x; float y; float z; };
  float axis[3];
} Axis3f;

struct vec3_s { uint32_t timestamp; float x; float y; float z; };
typedef struct vec3_s point_t;
typedef struct vec3_s velocity_t;
typedef struct vec3_s acc_t;
typedef struct vec3_s jerk_t;

typedef struct attitude_s { uint32_t timestamp; float roll; float pitch; float yaw; } attitude_t;

typedef struct quaternion_s {
  union {
    struct { float q0; float q1; float q2; float q3; };
    struct { float x; float y; float z; float w; };
  };
} quaternion_t;

typedef struct baro_s { float pressure; float temperature; float asl; } baro_t;

typedef struct sensorData_s {
  Axis3f acc;
  Axis3f gyro;
  Axis3f mag;
  baro_t baro;
  uint64_t interruptTimestamp;
} sensorData_t;

typedef struct state_s {
  attitude_t attitude;
  quaternion_t attitudeQuaternion;
  point_t position;
  velocity_t velocity;
  acc_t acc;
} state_t;

typedef enum control_mode_e {
  controlModeLegacy = 0,
  controlModeForceTorque = 1,
  controlModeForce = 2,
} control_mode_t;

typedef struct control_s {
  union {
    struct { int16_t roll; int16_t pitch; int16_t yaw; float thrust; };
    struct { float thrustSi; float torque[3]; };
    float normalizedForces[4];
  };
  control_mode_t controlMode;
} control_t;

typedef enum mode_e { modeDisable = 0, modeAbs, modeVelocity } stab_mode_t;

typedef struct setpoint_s {
  uint32_t timestamp;
  attitude_t attitude;
  attitude_t attitudeRate;
  quaternion_t attitudeQuaternion;
  float thrust;
  point_t position;
  velocity_t velocity;
  acc_t acceleration;
  jerk_t jerk;
  bool velocity_body;
  struct {
    stab_mode_t x; stab_mode_t y; stab_mode_t z;
    stab_mode_t roll; stab_mode_t pitch; stab_mode_t yaw; stab_mode_t quat;
  } mode;
} setpoint_t;

typedef enum {
  MeasurementTypeTDOA, MeasurementTypePosition, MeasurementTypePose, MeasurementTypeDistance,
  MeasurementTypeTOF, MeasurementTypeAbsoluteHeight, MeasurementTypeFlow,
  MeasurementTypeYawError, MeasurementTypeSweepAngle, MeasurementTypeGyroscope,
  MeasurementTypeAcceleration, MeasurementTypeBarometer,
} MeasurementType;

typedef enum { MeasurementSourceLocationService = 0, MeasurementSourceLighthouse = 1 } measurementSource_t;

typedef struct {
  union { point_t anchorPositions[2]; struct { point_t anchorPositionA; point_t anchorPositionB; }; };
  union { uint8_t anchorIds[2]; struct { uint8_t anchorIdA; uint8_t anchorIdB; }; };
  float distanceDiff;
  float stdDev;
} tdoaMeasurement_t;

typedef struct {
  union { struct { float x; float y; float z; }; float pos[3]; };
  float stdDev;
  measurementSource_t source;
} positionMeasurement_t;

typedef struct { uint32_t timestamp; float distance; float stdDev; } tofMeasurement_t;

typedef struct {
  uint32_t timestamp;
  union { struct { float dpixelx; float dpixely; }; float dpixel[2]; };
  float stdDevX;
  float stdDevY;
  float dt;
} flowMeasurement_t;

typedef struct {
  union { struct { float x; float y; float z; }; float pos[3]; };
  quaternion_t quat;
  float stdDevPos;
  float stdDevQuat;
} poseMeasurement_t;

typedef struct { uint32_t timestamp; float height; float stdDev; } heightMeasurement_t;
typedef struct { uint32_t timestamp; float yawError; float stdDev; } yawErrorMeasurement_t;

typedef struct { Axis3f gyro; } gyroscopeMeasurement_t;
typedef struct { Axis3f acc; } accelerationMeasurement_t;

typedef struct {
  MeasurementType type;
  union {
    tdoaMeasurement_t tdoa;
    positionMeasurement_t position;
    poseMeasurement_t pose;
    heightMeasurement_t height;
    yawErrorMeasurement_t yawError;
    tofMeasurement_t tof;
    flowMeasurement_t flow;
    gyroscopeMeasurement_t gyroscope;
    accelerationMeasurement_t acceleration;
  } data;
} measurement_t;

/* The stand-in is only useful if it has the real layouts: every size and offset that
 * CRAZYFLIE.md states (measured with gcc on the CF2 build) is asserted here, and the
 * offsets it implies by listing the fields in order (4-byte floats and timestamps). */
#include <stddef.h>
_Static_assert(sizeof(control_t) == 20, "control_t: 20 B");
_Static_assert(offsetof(control_t, thrustSi) == 0 && offsetof(control_t, torque) == 4,
               "control_t: force/torque union first");
_Static_assert(offsetof(control_t, controlMode) == 16, "control_t.controlMode at 16");
_Static_assert(sizeof(control_mode_t) == 1, "1-byte enums (arm-none-eabi short enums)");
_Static_assert(sizeof(setpoint_t) == 128, "setpoint_t: 128 B");
_Static_assert(offsetof(setpoint_t, attitude) == 4 && offsetof(setpoint_t, attitudeRate) == 20 &&
                   offsetof(setpoint_t, attitudeQuaternion) == 36 &&
                   offsetof(setpoint_t, thrust) == 52 && offsetof(setpoint_t, position) == 56 &&
                   offsetof(setpoint_t, velocity) == 72 &&
                   offsetof(setpoint_t, acceleration) == 88 && offsetof(setpoint_t, jerk) == 104,
               "setpoint_t field offsets");
_Static_assert(offsetof(setpoint_t, velocity_body) == 120, "setpoint_t.velocity_body at 120");
_Static_assert(offsetof(setpoint_t, mode) == 121 && sizeof(((setpoint_t *)0)->mode) == 7 &&
                   offsetof(setpoint_t, mode.quat) == 127,
               "setpoint_t.mode: 7 bytes at 121");
_Static_assert(sizeof(sensorData_t) == 56, "sensorData_t: 56 B");
_Static_assert(offsetof(sensorData_t, gyro) == 12 && offsetof(sensorData_t, baro) == 36,
               "sensorData_t field offsets");
_Static_assert(offsetof(sensorData_t, interruptTimestamp) == 48,
               "sensorData_t.interruptTimestamp at 48");
_Static_assert(sizeof(state_t) == 80, "state_t: 80 B");
_Static_assert(offsetof(state_t, attitudeQuaternion) == 16 && offsetof(state_t, position) == 32 &&
                   offsetof(state_t, velocity) == 48 && offsetof(state_t, acc) == 64,
               "state_t field offsets");
_Static_assert(offsetof(quaternion_t, x) == 0 && offsetof(quaternion_t, w) == 12,
               "quaternion_t stored x, y, z, w");
_Static_assert(sizeof(measurement_t) == 48, "measurement_t: 48 B");
_Static_assert(offsetof(measurement_t, type) == 0 && sizeof(MeasurementType) == 1,
               "measurement_t.type: one byte at 0");
_Static_assert(offsetof(measurement_t, data) == 4, "measurement_t union at 4");
_Static_assert(MeasurementTypeTOF == 4 && MeasurementTypeFlow == 6 &&
                   MeasurementTypeGyroscope == 9 && MeasurementTypeAcceleration == 10 &&
                   MeasurementTypePosition == 1 && MeasurementTypeBarometer == 11,
               "measurement type numbers");
_Static_assert(offsetof(flowMeasurement_t, dpixelx) == 4 && offsetof(flowMeasurement_t, dt) == 20,
               "flow payload: timestamp, dpixelx, dpixely, stdDevX, stdDevY, dt");
_Static_assert(offsetof(tofMeasurement_t, distance) == 4 && offsetof(tofMeasurement_t, stdDev) == 8,
               "ToF payload: timestamp, distance, stdDev");
_Static_assert(offsetof(positionMeasurement_t, stdDev) == 12 &&
                   offsetof(positionMeasurement_t, source) == 16,
               "position payload: x, y, z, stdDev, source");
