/*
 * rfr out-of-tree controller and estimator: C glue between the Crazyflie firmware and
 * the Rust staticlib (include/rfr.h). Logic, units and rates live in Rust; this file
 * only copies the firmware's structs into the ABI's (same layouts, checked below),
 * drains the measurement queue on every call, and registers params and logs.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "FreeRTOS.h"
#include "task.h"

#include "app.h"
#include "controller.h"
#include "estimator.h"
#include "log.h"
#include "param.h"
#include "stabilizer_types.h"
#include "supervisor.h"

#include "rfr.h"

/* The Rust side asserts its layouts against CRAZYFLIE.md; here every field the Rust
 * side reads or writes is checked against the firmware's own headers, so the pointer
 * casts below are sound for the firmware this file is compiled with. */
#define RFR_SAME(fw_t, fw_f, rfr_t, rfr_f) \
  _Static_assert(offsetof(fw_t, fw_f) == offsetof(rfr_t, rfr_f), #fw_t "." #fw_f)
_Static_assert(sizeof(control_t) == sizeof(RfrControl), "control_t");
RFR_SAME(control_t, thrustSi, RfrControl, thrust_si);
RFR_SAME(control_t, torque, RfrControl, torque);
RFR_SAME(control_t, controlMode, RfrControl, control_mode);
_Static_assert(sizeof(((control_t *)0)->controlMode) == 1, "controlMode is one byte");
_Static_assert(sizeof(setpoint_t) == sizeof(RfrSetpoint), "setpoint_t");
RFR_SAME(setpoint_t, attitude, RfrSetpoint, attitude);
RFR_SAME(setpoint_t, attitudeRate, RfrSetpoint, attitude_rate);
RFR_SAME(setpoint_t, attitudeQuaternion, RfrSetpoint, attitude_quaternion);
RFR_SAME(setpoint_t, thrust, RfrSetpoint, thrust);
RFR_SAME(setpoint_t, position, RfrSetpoint, position);
RFR_SAME(setpoint_t, velocity, RfrSetpoint, velocity);
RFR_SAME(setpoint_t, acceleration, RfrSetpoint, acceleration);
RFR_SAME(setpoint_t, jerk, RfrSetpoint, jerk);
RFR_SAME(setpoint_t, velocity_body, RfrSetpoint, velocity_body);
RFR_SAME(setpoint_t, mode.x, RfrSetpoint, mode.x);
RFR_SAME(setpoint_t, mode.yaw, RfrSetpoint, mode.yaw);
RFR_SAME(setpoint_t, mode.quat, RfrSetpoint, mode.quat);
RFR_SAME(setpoint_t, attitudeQuaternion.w, RfrSetpoint, attitude_quaternion.w);
_Static_assert(sizeof(sensorData_t) == sizeof(RfrSensorData), "sensorData_t");
RFR_SAME(sensorData_t, acc, RfrSensorData, acc);
RFR_SAME(sensorData_t, gyro, RfrSensorData, gyro);
RFR_SAME(sensorData_t, interruptTimestamp, RfrSensorData, interrupt_timestamp);
_Static_assert(sizeof(state_t) == sizeof(RfrState), "state_t");
RFR_SAME(state_t, attitude.pitch, RfrState, attitude.pitch);
RFR_SAME(state_t, attitudeQuaternion.x, RfrState, attitude_quaternion.x);
RFR_SAME(state_t, attitudeQuaternion.w, RfrState, attitude_quaternion.w);
RFR_SAME(state_t, position, RfrState, position);
RFR_SAME(state_t, velocity, RfrState, velocity);
RFR_SAME(state_t, acc, RfrState, acc);
_Static_assert(sizeof(measurement_t) == sizeof(RfrMeasurement), "measurement_t");
RFR_SAME(measurement_t, type, RfrMeasurement, kind);
_Static_assert(sizeof(((measurement_t *)0)->type) == 1, "measurement type is one byte");
RFR_SAME(measurement_t, data, RfrMeasurement, data);
RFR_SAME(measurement_t, data.flow.dpixelx, RfrMeasurement, data.flow.dpixelx);
RFR_SAME(measurement_t, data.flow.stdDevY, RfrMeasurement, data.flow.std_dev_y);
RFR_SAME(measurement_t, data.flow.dt, RfrMeasurement, data.flow.dt);
RFR_SAME(measurement_t, data.tof.distance, RfrMeasurement, data.tof.distance);
RFR_SAME(measurement_t, data.tof.stdDev, RfrMeasurement, data.tof.std_dev);
RFR_SAME(measurement_t, data.position.stdDev, RfrMeasurement, data.position.std_dev);
RFR_SAME(measurement_t, data.pose.x, RfrMeasurement, data.pose.x);
RFR_SAME(measurement_t, data.pose.z, RfrMeasurement, data.pose.z);
RFR_SAME(measurement_t, data.pose.quat.x, RfrMeasurement, data.pose.quat.x);
RFR_SAME(measurement_t, data.pose.quat.w, RfrMeasurement, data.pose.quat.w);
RFR_SAME(measurement_t, data.pose.stdDevPos, RfrMeasurement, data.pose.std_dev_pos);
RFR_SAME(measurement_t, data.pose.stdDevQuat, RfrMeasurement, data.pose.std_dev_quat);
RFR_SAME(measurement_t, data.yawError.yawError, RfrMeasurement, data.yaw_error.yaw_error);
RFR_SAME(measurement_t, data.yawError.stdDev, RfrMeasurement, data.yaw_error.std_dev);
RFR_SAME(measurement_t, data.height.height, RfrMeasurement, data.height.height);
RFR_SAME(measurement_t, data.height.stdDev, RfrMeasurement, data.height.std_dev);
RFR_SAME(measurement_t, data.gyroscope.gyro.z, RfrMeasurement, data.gyroscope.z);
RFR_SAME(measurement_t, data.acceleration.acc.z, RfrMeasurement, data.acceleration.z);
_Static_assert(MeasurementTypePosition == MEAS_POSITION && MeasurementTypeTOF == MEAS_TOF &&
                   MeasurementTypeFlow == MEAS_FLOW && MeasurementTypeGyroscope == MEAS_GYROSCOPE &&
                   MeasurementTypeAcceleration == MEAS_ACCELERATION &&
                   MeasurementTypePose == MEAS_POSE && MeasurementTypeYawError == MEAS_YAW_ERROR &&
                   MeasurementTypeAbsoluteHeight == MEAS_ABSOLUTE_HEIGHT &&
                   MeasurementTypeTDOA == MEAS_TDOA && MeasurementTypeDistance == MEAS_DISTANCE &&
                   MeasurementTypeSweepAngle == MEAS_SWEEP_ANGLE &&
                   MeasurementTypeBarometer == MEAS_BAROMETER,
               "measurement type numbers");
_Static_assert(controlModeForceTorque == CONTROL_MODE_FORCE_TORQUE && modeAbs == MODE_ABS &&
                   modeVelocity == MODE_VELOCITY,
               "mode numbers");

void appMain(void) {
  /* Nothing to do here: the stabilizer task calls the hooks below. */
  while (1) {
    vTaskDelay(M2T(1000));
  }
}

void controllerOutOfTreeInit(void) { rfr_controller_init(); }

bool controllerOutOfTreeTest(void) { return rfr_controller_test(); }

/* ANCHOR: app_hooks */
void controllerOutOfTree(control_t *control, const setpoint_t *setpoint,
                         const sensorData_t *sensors, const state_t *state,
                         const uint32_t stabilizerStep) {
  /* The firmware's structs are passed as the ABI's (same layouts, asserted above): no
   * copies on the stabilizer task's stack. The Rust side is a separate compilation
   * unit that reads the bytes, so C's type-based aliasing rules are not in play. */
  rfr_controller_step((RfrControl *)control, (const RfrSetpoint *)setpoint,
                      (const RfrSensorData *)sensors, (const RfrState *)state,
                      stabilizerStep);
}
/* ANCHOR_END: app_hooks */

void estimatorOutOfTreeInit(void) { rfr_estimator_init(); }

bool estimatorOutOfTreeTest(void) { return rfr_estimator_test(); }

void estimatorOutOfTree(state_t *state, const uint32_t stabilizerStep) {
  measurement_t m;
  /* Drain the whole queue: one gyro + one acc entry arrive every tick. */
  while (estimatorDequeue(&m)) {
    rfr_estimator_push_measurement((const RfrMeasurement *)&m);
  }
  rfr_estimator_set_flying(supervisorIsFlying());
  rfr_estimator_step((RfrState *)state, stabilizerStep);
}

/* Tunables (cfclient / cflib: group "rfr"). Gains apply at the next controller run;
 * estimator noise values when est_reset is set to 1. */
PARAM_GROUP_START(rfr)
PARAM_ADD(PARAM_FLOAT, kp_xy, &rfr_params.kp_xy)
PARAM_ADD(PARAM_FLOAT, kp_z, &rfr_params.kp_z)
PARAM_ADD(PARAM_FLOAT, kd_xy, &rfr_params.kd_xy)
PARAM_ADD(PARAM_FLOAT, kd_z, &rfr_params.kd_z)
PARAM_ADD(PARAM_FLOAT, ki_xy, &rfr_params.ki_xy)
PARAM_ADD(PARAM_FLOAT, ki_z, &rfr_params.ki_z)
PARAM_ADD(PARAM_FLOAT, kr_xy, &rfr_params.kr_xy)
PARAM_ADD(PARAM_FLOAT, kr_z, &rfr_params.kr_z)
PARAM_ADD(PARAM_FLOAT, kw_xy, &rfr_params.kw_xy)
PARAM_ADD(PARAM_FLOAT, kw_z, &rfr_params.kw_z)
PARAM_ADD(PARAM_FLOAT, ki_att_xy, &rfr_params.ki_att_xy)
PARAM_ADD(PARAM_FLOAT, ki_att_z, &rfr_params.ki_att_z)
PARAM_ADD(PARAM_FLOAT, mass, &rfr_params.mass)
PARAM_ADD(PARAM_FLOAT, est_acc_xy, &rfr_params.est_acc_xy)
PARAM_ADD(PARAM_FLOAT, est_acc_z, &rfr_params.est_acc_z)
PARAM_ADD(PARAM_FLOAT, est_gyro, &rfr_params.est_gyro)
PARAM_ADD(PARAM_UINT8, est_reset, &rfr_params.est_reset)
PARAM_GROUP_STOP(rfr)

LOG_GROUP_START(rfr)
LOG_ADD(LOG_FLOAT, thrust, &rfr_log.thrust)
LOG_ADD(LOG_FLOAT, tau_x, &rfr_log.torque_x)
LOG_ADD(LOG_FLOAT, tau_y, &rfr_log.torque_y)
LOG_ADD(LOG_FLOAT, tau_z, &rfr_log.torque_z)
LOG_ADD(LOG_FLOAT, m1, &rfr_log.m1)
LOG_ADD(LOG_FLOAT, m2, &rfr_log.m2)
LOG_ADD(LOG_FLOAT, m3, &rfr_log.m3)
LOG_ADD(LOG_FLOAT, m4, &rfr_log.m4)
LOG_ADD(LOG_UINT32, ctrl_runs, &rfr_log.ctrl_runs)
LOG_ADD(LOG_UINT32, ctrl_faults, &rfr_log.ctrl_faults)
LOG_ADD(LOG_UINT32, param_rej, &rfr_log.param_rejects)
LOG_ADD(LOG_UINT32, est_pred, &rfr_log.est_predictions)
LOG_ADD(LOG_UINT32, est_fused, &rfr_log.est_fused)
LOG_ADD(LOG_UINT32, est_gated, &rfr_log.est_gated)
LOG_ADD(LOG_UINT32, est_rej, &rfr_log.est_rejected)
LOG_ADD(LOG_UINT32, est_faults, &rfr_log.est_faults)
LOG_ADD(LOG_UINT32, est_ignored, &rfr_log.est_ignored)
LOG_ADD(LOG_UINT32, ign_tdoa, &rfr_log.est_ign_tdoa)
LOG_ADD(LOG_UINT32, ign_dist, &rfr_log.est_ign_dist)
LOG_ADD(LOG_UINT32, ign_sweep, &rfr_log.est_ign_sweep)
LOG_ADD(LOG_UINT32, ign_baro, &rfr_log.est_ign_baro)
LOG_GROUP_STOP(rfr)
