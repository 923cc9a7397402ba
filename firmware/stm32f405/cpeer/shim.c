/* Entry points of the benchmark firmware into the Crazyflie firmware's own C (compiled
 * from the snapshot at benchmark time by build.py, never committed). Loading inputs into
 * the firmware's structs happens in the *_load functions, outside the measured regions;
 * the *_run functions are what the benchmark measures: the firmware's calls and nothing
 * else. Units are those each firmware function takes, converted by the Rust side. */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "math3d.h"
#include "controller_lee.h"
#include "kalman_core.h"
#include "mm_flow.h"
#include "mm_position.h"
#include "mm_tof.h"
#include "power_distribution.h"
#include "stabilizer_types.h"

void assertFail(char *exp, char *file, int line)
{
  (void)exp;
  (void)file;
  (void)line;
  for (;;) {
  }
}

/* newlib's libm sets errno on domain errors; the firmware gets it from newlib's libc. */
int *__errno(void)
{
  static int e;
  return &e;
}

/* ---- Lee controller + power distribution ---- */
static controllerLee_t lee;
static control_t lee_control;
static setpoint_t lee_setpoint;
static sensorData_t lee_sensors;
static state_t lee_state;
static motors_thrust_uncapped_t lee_uncapped;
static motors_thrust_pwm_t lee_pwm;

void rfr_c_lee_init(void)
{
  controllerLeeInit(&lee);
  powerDistributionInit();
}

/* r: position[3] m, velocity[3], acceleration[3], jerk[3], yaw deg, yaw rate deg/s;
 * x: position[3], velocity[3], quaternion x, y, z, w, gyro[3] deg/s. */
void rfr_c_lee_load(const float *r, const float *x)
{
  memset(&lee_setpoint, 0, sizeof(lee_setpoint));
  lee_setpoint.mode.x = modeAbs;
  lee_setpoint.mode.y = modeAbs;
  lee_setpoint.mode.z = modeAbs;
  lee_setpoint.mode.yaw = modeAbs;
  lee_setpoint.position.x = r[0];
  lee_setpoint.position.y = r[1];
  lee_setpoint.position.z = r[2];
  lee_setpoint.velocity.x = r[3];
  lee_setpoint.velocity.y = r[4];
  lee_setpoint.velocity.z = r[5];
  lee_setpoint.acceleration.x = r[6];
  lee_setpoint.acceleration.y = r[7];
  lee_setpoint.acceleration.z = r[8];
  lee_setpoint.jerk.x = r[9];
  lee_setpoint.jerk.y = r[10];
  lee_setpoint.jerk.z = r[11];
  lee_setpoint.attitude.yaw = r[12];
  lee_setpoint.attitudeRate.yaw = r[13];
  lee_state.position.x = x[0];
  lee_state.position.y = x[1];
  lee_state.position.z = x[2];
  lee_state.velocity.x = x[3];
  lee_state.velocity.y = x[4];
  lee_state.velocity.z = x[5];
  lee_state.attitudeQuaternion.x = x[6];
  lee_state.attitudeQuaternion.y = x[7];
  lee_state.attitudeQuaternion.z = x[8];
  lee_state.attitudeQuaternion.w = x[9];
  lee_sensors.gyro.x = x[10];
  lee_sensors.gyro.y = x[11];
  lee_sensors.gyro.z = x[12];
}

/* One controller step at an attitude-rate tick, then the power distribution and its cap,
 * as the stabilizer loop runs them. */
void rfr_c_lee_run(void)
{
  controllerLee(&lee, &lee_control, &lee_setpoint, &lee_sensors, &lee_state, 0);
  powerDistribution(&lee_control, &lee_uncapped);
  powerDistributionCap(&lee_uncapped, &lee_pwm);
}

float rfr_c_lee_thrust(void)
{
  return lee_control.thrustSi;
}

/* The last step's torque (N·m), for the comparison with rfr's firmware-compatible step. */
void rfr_c_lee_torque(float *out)
{
  out[0] = lee_control.torque[0];
  out[1] = lee_control.torque[1];
  out[2] = lee_control.torque[2];
}

/* The controller's model after init: mass (kg), J diagonal (kg·m²). */
void rfr_c_lee_model(float *out)
{
  out[0] = lee.mass;
  out[1] = lee.J.x;
  out[2] = lee.J.y;
  out[3] = lee.J.z;
}

/* ---- Kalman core ---- */
static kalmanCoreData_t kc;
static kalmanCoreParams_t kp;
static Axis3f kc_acc, kc_gyro, kc_gyro_latest;
static flowMeasurement_t kc_flow;
static tofMeasurement_t kc_tof;
static positionMeasurement_t kc_pos;
static uint32_t kc_now;

void rfr_c_kalman_init(float x, float y, float z)
{
  kalmanCoreDefaultParams(&kp);
  kp.initialX = x;
  kp.initialY = y;
  kp.initialZ = z;
  kalmanCoreInit(&kc, &kp, 0);
}

/* The 10 ms means of the IMU at time `now_ms`, in the units the firmware's sub-samplers
 * hand to kalmanCorePredict (m/s², rad/s). */
void rfr_c_kalman_load_imu(const float *acc, const float *gyro, uint32_t now_ms)
{
  kc_acc.x = acc[0];
  kc_acc.y = acc[1];
  kc_acc.z = acc[2];
  kc_gyro.x = gyro[0];
  kc_gyro.y = gyro[1];
  kc_gyro.z = gyro[2];
  kc_now = now_ms;
}

void rfr_c_kalman_predict(void)
{
  kalmanCorePredict(&kc, &kp, &kc_acc, &kc_gyro, kc_now, true);
  kalmanCoreAddProcessNoise(&kc, &kp, kc_now);
}

bool rfr_c_kalman_finalize(void)
{
  return kalmanCoreFinalize(&kc);
}

/* Accumulated pixels, their std (px), dt (s); the latest gyro sample (deg/s). */
void rfr_c_kalman_load_flow(float dpx, float dpy, float std, float dt, const float *gyro)
{
  kc_flow.dpixelx = dpx;
  kc_flow.dpixely = dpy;
  kc_flow.stdDevX = std;
  kc_flow.stdDevY = std;
  kc_flow.dt = dt;
  kc_gyro_latest.x = gyro[0];
  kc_gyro_latest.y = gyro[1];
  kc_gyro_latest.z = gyro[2];
}

void rfr_c_kalman_flow(void)
{
  kalmanCoreUpdateWithFlow(&kc, &kc_flow, &kc_gyro_latest);
}

void rfr_c_kalman_load_tof(float distance, float std)
{
  kc_tof.distance = distance;
  kc_tof.stdDev = std;
}

void rfr_c_kalman_tof(void)
{
  kalmanCoreUpdateWithTof(&kc, &kc_tof);
}

void rfr_c_kalman_load_position(float x, float y, float z, float std)
{
  kc_pos.x = x;
  kc_pos.y = y;
  kc_pos.z = z;
  kc_pos.stdDev = std;
}

void rfr_c_kalman_position(void)
{
  kalmanCoreUpdateWithPosition(&kc, &kc_pos);
}

/* Position estimate (m), for the benchmark's sanity check. */
void rfr_c_kalman_position_estimate(float *out)
{
  out[0] = kc.S[KC_STATE_X];
  out[1] = kc.S[KC_STATE_Y];
  out[2] = kc.S[KC_STATE_Z];
}
