/*
 * C test program of the rfr staticlib, built with arm-none-eabi-gcc and the Crazyflie's
 * flags and run under QEMU (netduinoplus2 = STM32F405). It calls the ABI the way the
 * app's glue does (init, test, queue entries as measurement_t, estimator then
 * controller every 1 kHz tick), checks the results, feeds bad input, and measures the
 * peak stack of every call by painting. Prints "N passed, N failed"; exit status 0 only
 * when every check passed.
 */
#include <stdint.h>
#include <string.h>

#include "controller.h"
#include "estimator.h"
#include "rfr.h"

void semihost_puts(const char *s);

static int passed, failed;

static void put_u(uint32_t v) {
  char b[12];
  int i = 11;
  b[i] = 0;
  do {
    b[--i] = (char)('0' + v % 10);
    v /= 10;
  } while (v && i > 0);
  semihost_puts(&b[i]);
}

static void check(int ok, const char *what) {
  semihost_puts(ok ? "ok   " : "FAIL ");
  semihost_puts(what);
  semihost_puts("\n");
  if (ok) {
    passed++;
  } else {
    failed++;
  }
}

static int is_fin(float x) { return x == x && x - x == 0.0f; }

/* ------------------------------------------------------------- stack painting */
#define PAINT_WORDS 1024u /* 4 KB below the caller's stack pointer */
#define PAINT 0xC0FFEE11u

static void paint(uint32_t *top) {
  for (uint32_t i = 1; i <= PAINT_WORDS; ++i) top[-(int32_t)i] = PAINT;
}

/* Bytes used below `top` since painting (the deepest overwritten word). */
static uint32_t used(uint32_t *top) {
  uint32_t i = PAINT_WORDS;
  while (i > 0 && top[-(int32_t)i] == PAINT) --i;
  return i * 4u;
}

/* The stack budget of every call (issue 8): 1 KB of the stabilizer task's 1.8 KB. */
#define STACK_BUDGET 1024u
/* The very first estimator init (on the firmware's 1.2 KB system task) initialises the
 * filter in place in its static, as every later one: held to the 1 KB budget too. */
#define STABILIZER_STACK 1800u
/* IMU pushes while the MEKF's state supervisor re-initialises the filter (absurd
 * acceleration): reported against the budget in the README, checked here against the
 * stabilizer task's stack like the first init. */
#define SUPERVISOR "rfr_estimator_push_measurement (MEKF supervisor re-init)"

struct stack_max {
  const char *name;
  uint32_t bytes;
};
static struct stack_max stacks[16];
static int n_stacks;

static void record(const char *name, uint32_t bytes) {
  for (int i = 0; i < n_stacks; ++i) {
    if (stacks[i].name == name) {
      if (bytes > stacks[i].bytes) stacks[i].bytes = bytes;
      return;
    }
  }
  if (n_stacks < 16) {
    stacks[n_stacks].name = name;
    stacks[n_stacks].bytes = bytes;
    n_stacks++;
  }
}

/* Runs `call` on a painted stack and records its peak use, counted from the caller's
 * stack pointer. The 64 bytes right below it are left unpainted (paint() runs there),
 * so a call using less than 64 bytes reads as 64. */
#define MEASURE(name, call)                                              \
  do {                                                                   \
    uint32_t sp_;                                                        \
    __asm volatile("mov %0, sp" : "=r"(sp_));                            \
    uint32_t *top_ = (uint32_t *)((sp_ - 64u) & ~3u);                    \
    paint(top_);                                                         \
    call;                                                                \
    record(name, used(top_) + (sp_ - (uint32_t)(uintptr_t)top_));       \
  } while (0)

/* ------------------------------------------------------------- queue entries */
static RfrMeasurement imu(uint8_t kind, float x, float y, float z) {
  RfrMeasurement m;
  memset(&m, 0, sizeof m);
  m.kind = kind;
  m.data.gyroscope.x = x;
  m.data.gyroscope.y = y;
  m.data.gyroscope.z = z;
  return m;
}

static bool push(const RfrMeasurement *m) {
  bool r = false;
  MEASURE("rfr_estimator_push_measurement", r = rfr_estimator_push_measurement(m));
  return r;
}

/* ---------------------------------------- the app's glue (crazyflie-app/src/rfr_app.c)
 * linked against stand-in firmware headers (fw-mock/): a 20-entry queue as the
 * firmware's, supervisorIsFlying, vTaskDelay. */
#define QUEUE_LEN 20
static measurement_t queue[QUEUE_LEN];
static int q_head, q_len;

static bool enqueue(const measurement_t *m) {
  if (q_len == QUEUE_LEN) return false;
  queue[(q_head + q_len) % QUEUE_LEN] = *m;
  q_len++;
  return true;
}

bool estimatorDequeue(measurement_t *m) {
  if (q_len == 0) return false;
  *m = queue[q_head];
  q_head = (q_head + 1) % QUEUE_LEN;
  q_len--;
  return true;
}

bool supervisorIsFlying(void) { return true; }
void vTaskDelay(uint32_t ticks) { (void)ticks; }

static int glue_tests(void) {
  MEASURE("estimatorOutOfTreeInit (glue)", estimatorOutOfTreeInit());
  MEASURE("controllerOutOfTreeInit (glue)", controllerOutOfTreeInit());
  check(estimatorOutOfTreeTest() && controllerOutOfTreeTest(), "glue: init and test hooks");
  state_t st;
  setpoint_t sp;
  sensorData_t se;
  control_t ctl;
  memset(&st, 0, sizeof st);
  memset(&sp, 0, sizeof sp);
  memset(&se, 0, sizeof se);
  memset(&ctl, 0, sizeof ctl);
  sp.position.z = 0.3f;
  sp.mode.x = sp.mode.y = sp.mode.z = modeAbs;
  sp.mode.yaw = modeAbs;
  se.acc.z = 1.0f;
  int full_queue_ok = 1, drained = 1;
  for (uint32_t tick = 1; tick <= 500; ++tick) {
    measurement_t m;
    memset(&m, 0, sizeof m);
    /* Every 10th tick a full queue (10 IMU pairs, as if the estimator had stalled). */
    int pairs = (tick % 10 == 0) ? 10 : 1;
    for (int i = 0; i < pairs; ++i) {
      m.type = MeasurementTypeGyroscope;
      m.data.gyroscope.gyro.x = m.data.gyroscope.gyro.y = m.data.gyroscope.gyro.z = 0.0f;
      full_queue_ok &= enqueue(&m);
      m.type = MeasurementTypeAcceleration;
      m.data.acceleration.acc.x = m.data.acceleration.acc.y = 0.0f;
      m.data.acceleration.acc.z = 1.0f;
      full_queue_ok &= enqueue(&m);
    }
    if (tick % 25 == 0 && q_len < QUEUE_LEN) {
      memset(&m, 0, sizeof m);
      m.type = MeasurementTypeTOF;
      m.data.tof.distance = 0.3f;
      m.data.tof.stdDev = 0.01f;
      enqueue(&m);
    }
    if (tick % 10 == 5) {
      memset(&m, 0, sizeof m);
      m.type = MeasurementTypePosition;
      m.data.position.z = 0.3f;
      m.data.position.stdDev = 0.01f;
      enqueue(&m);
    }
    MEASURE("estimatorOutOfTree (glue)", estimatorOutOfTree(&st, tick));
    drained &= q_len == 0;
    MEASURE("controllerOutOfTree (glue)", controllerOutOfTree(&ctl, &sp, &se, &st, tick));
  }
  check(full_queue_ok && drained, "glue: queue drained on every call, full queues included");
  check(st.position.z > 0.29f && st.position.z < 0.31f, "glue: state_t written (z = 0.3 m)");
  check(ctl.controlMode == controlModeForceTorque && ctl.thrustSi > 0.28f && ctl.thrustSi < 0.29f,
        "glue: control_t force/torque, hover thrust");

  /* A full queue of 20 mixed entries in one tick, bad ones among them, then a tick with
   * an empty queue: every entry consumed, bad ones refused and counted, finite output. */
  uint32_t faults0 = rfr_log.est_faults, ignored0 = rfr_log.est_ignored;
  uint32_t rejected0 = rfr_log.est_rejected;
  float nan = __builtin_nanf(""), inf = __builtin_inff();
  for (int i = 0; i < QUEUE_LEN; ++i) {
    measurement_t m;
    memset(&m, 0, sizeof m);
    switch (i % 5) {
      case 0:
        m.type = MeasurementTypeGyroscope;
        m.data.gyroscope.gyro.x = (i == 5) ? nan : 1.0f;
        m.data.gyroscope.gyro.y = (i == 10) ? 1e9f : 0.0f;
        break;
      case 1:
        m.type = MeasurementTypeAcceleration;
        m.data.acceleration.acc.z = (i == 6) ? inf : 1.0f;
        break;
      case 2:
        m.type = MeasurementTypeFlow;
        m.data.flow.dpixelx = (i == 7) ? nan : 0.5f;
        m.data.flow.stdDevX = m.data.flow.stdDevY = 2.0f;
        m.data.flow.dt = (i == 12) ? -1.0f : 0.01f;
        break;
      case 3:
        m.type = MeasurementTypeTOF;
        m.data.tof.distance = (i == 8) ? -inf : 0.3f;
        m.data.tof.stdDev = 0.01f;
        break;
      default:
        m.type = (i == 4) ? MeasurementTypeBarometer : MeasurementTypePosition;
        m.data.position.z = 0.3f;
        m.data.position.stdDev = (i == 9) ? nan : 0.01f;
        break;
    }
    enqueue(&m);
  }
  int burst_full = q_len == QUEUE_LEN;
  MEASURE("estimatorOutOfTree (glue)", estimatorOutOfTree(&st, 501));
  int burst_drained = q_len == 0;
  MEASURE("controllerOutOfTree (glue)", controllerOutOfTree(&ctl, &sp, &se, &st, 502));
  MEASURE("estimatorOutOfTree (glue)", estimatorOutOfTree(&st, 502)); /* empty queue */
  MEASURE("controllerOutOfTree (glue)", controllerOutOfTree(&ctl, &sp, &se, &st, 504));
  check(burst_full && burst_drained, "glue: 20 mixed entries in one tick drained, none next tick");
  /* 3 IMU entries refused at the ABI (NaN, 1e9 deg/s, inf); NaN flow, negative flow dt,
   * -inf range and NaN position std refused by the MEKF; the barometer entry ignored. */
  check(rfr_log.est_faults == faults0 + 3 && rfr_log.est_rejected >= rejected0 + 4 &&
            rfr_log.est_ignored == ignored0 + 1,
        "glue: bad entries refused and counted, unused type ignored");
  check(is_fin(st.position.z) && st.position.z > 0.25f && st.position.z < 0.35f &&
            is_fin(ctl.thrustSi) && ctl.thrustSi > 0.0f,
        "glue: estimate and command finite after the burst");
  return 0;
}

int main(void) {
  semihost_puts("rfr C ABI test (arm-none-eabi-gcc, -mcpu=cortex-m4 -mfloat-abi=hard)\n");

  MEASURE("rfr_estimator_init (first: builds the filter in place)", rfr_estimator_init());
  MEASURE("rfr_estimator_init", rfr_estimator_init()); /* in place from now on */
  MEASURE("rfr_controller_init", rfr_controller_init());
  check(rfr_controller_test() && rfr_estimator_test(), "init and test hooks");
  check(rfr_params.mass > 0.028f && rfr_params.mass < 0.030f && rfr_params.kp_xy == 16.0f,
        "rfr_params holds the defaults (LeeGains::tuned) after init");

  /* Hover at 0.5 m, level, at rest: IMU every tick, ToF at 40 Hz, flow at 100 Hz,
   * a position fix at 10 Hz; the estimate feeds the controller as in the firmware. */
  RfrState state;
  RfrSetpoint sp;
  RfrSensorData sensors;
  RfrControl control;
  memset(&state, 0, sizeof state);
  memset(&sp, 0, sizeof sp);
  memset(&sensors, 0, sizeof sensors);
  memset(&control, 0, sizeof control);
  sp.position.z = 0.5f;
  sp.mode.x = sp.mode.y = sp.mode.z = MODE_ABS;
  sp.mode.yaw = MODE_ABS;
  sensors.acc.z = 1.0f;
  int accepted = 1, finite_all = 1;
  for (uint32_t tick = 1; tick <= 2000; ++tick) {
    RfrMeasurement g = imu(MEAS_GYROSCOPE, 0.0f, 0.0f, 0.0f);
    RfrMeasurement a = imu(MEAS_ACCELERATION, 0.0f, 0.0f, 1.0f);
    accepted &= push(&g) && push(&a);
    if (tick % 25 == 0) {
      RfrMeasurement t;
      memset(&t, 0, sizeof t);
      t.kind = MEAS_TOF;
      t.data.tof.distance = 0.5f;
      t.data.tof.std_dev = 0.01f;
      push(&t);
    }
    if (tick % 10 == 0) {
      RfrMeasurement f;
      memset(&f, 0, sizeof f);
      f.kind = MEAS_FLOW;
      f.data.flow.std_dev_x = f.data.flow.std_dev_y = 2.0f;
      f.data.flow.dt = 0.01f;
      push(&f);
      MEASURE("rfr_estimator_push_position",
              rfr_estimator_push_position(0.0f, 0.0f, 0.5f, 0.01f));
    }
    MEASURE("rfr_estimator_set_flying", rfr_estimator_set_flying(true));
    MEASURE("rfr_estimator_step", rfr_estimator_step(&state, tick));
    MEASURE("rfr_controller_step", rfr_controller_step(&control, &sp, &sensors, &state, tick));
    finite_all &= is_fin(control.thrust_si) && is_fin(control.torque[0]) &&
                  is_fin(control.torque[1]) && is_fin(control.torque[2]);
  }
  check(accepted, "every IMU queue entry accepted");
  check(finite_all, "force/torque always finite");
  check(rfr_log.est_predictions == 200, "MEKF predicted at 100 Hz (200 in 2 s)");
  check(rfr_log.ctrl_runs == 1000, "controller ran at 500 Hz (1000 in 2 s)");
  check(state.position.z > 0.49f && state.position.z < 0.51f, "estimate holds 0.5 m");
  check(state.attitude_quaternion.w > 0.9999f && state.acc.z > -0.01f && state.acc.z < 0.01f,
        "state_t level, gravity removed from acc");
  check(control.control_mode == CONTROL_MODE_FORCE_TORQUE, "control_t in force/torque mode");
  check(control.thrust_si > 0.28f && control.thrust_si < 0.29f,
        "hover thrust = 29 g * 9.81 at the setpoint");

  /* The other setpoint paths, measured too: attitude (legacy Euler, sin/cos of each
   * angle), rate, and absurd angles (refused before any sin/cos). */
  {
    RfrSetpoint att;
    memset(&att, 0, sizeof att);
    att.mode.roll = att.mode.pitch = att.mode.yaw = MODE_ABS;
    att.attitude.roll = 10.0f;
    att.attitude.pitch = -5.0f;
    att.attitude.yaw = 170.0f;
    att.thrust = 30000.0f;
    for (uint32_t t = 2002; t < 2010; t += 2)
      MEASURE("rfr_controller_step", rfr_controller_step(&control, &att, &sensors, &state, t));
    int att_ok = is_fin(control.thrust_si) && control.thrust_si > 0.0f;
    att.attitude.yaw = 1e30f;
    att.attitude.roll = -3e9f;
    uint32_t f0 = rfr_log.ctrl_faults;
    MEASURE("rfr_controller_step", rfr_controller_step(&control, &att, &sensors, &state, 2010));
    check(att_ok && rfr_log.ctrl_faults == f0 + 1 && is_fin(control.thrust_si),
          "attitude setpoint flies; absurd angles refused (counted), output finite");
    RfrSetpoint rate;
    memset(&rate, 0, sizeof rate);
    rate.mode.roll = rate.mode.pitch = rate.mode.yaw = MODE_VELOCITY;
    rate.attitude_rate.yaw = 90.0f;
    rate.thrust = 30000.0f;
    MEASURE("rfr_controller_step", rfr_controller_step(&control, &rate, &sensors, &state, 2012));
    /* Back to hover for what follows. */
    for (uint32_t t = 2014; t < 2100; t += 2) rfr_controller_step(&control, &sp, &sensors, &state, t);
  }

  /* Bad input: NaN/inf entries, absurd dt, a burst, null pointers. */
  uint32_t faults0 = rfr_log.est_faults;
  RfrMeasurement nan_gyro = imu(MEAS_GYROSCOPE, __builtin_nanf(""), 0.0f, 0.0f);
  RfrMeasurement inf_acc = imu(MEAS_ACCELERATION, 0.0f, __builtin_inff(), 1.0f);
  check(!push(&nan_gyro) && !push(&inf_acc) && rfr_log.est_faults == faults0 + 2,
        "NaN/inf IMU entries refused and counted");
  check(!rfr_estimator_push_flow(3.0f, 1.0f, 2.0f, 1e9f) &&
            !rfr_estimator_push_tof(__builtin_nanf(""), 0.01f),
        "absurd flow dt and NaN range not fused");
  int burst_ok = 1;
  for (int i = 0; i < 20; ++i) {
    RfrMeasurement g = imu(MEAS_GYROSCOPE, 1.0f, -1.0f, 0.5f);
    RfrMeasurement a = imu(MEAS_ACCELERATION, 0.0f, 0.0f, 1.0f);
    burst_ok &= push(&g) && push(&a);
  }
  check(burst_ok, "a burst of 40 queue entries drained");
  /* 1 s of 29 G upwards (inside the accepted range): the estimate's velocity leaves the
   * MEKF's bounds and its supervisor re-initialises it inside an IMU push; measured as
   * its own entry, the deepest estimator path that input can reach. */
  {
    for (int i = 0; i < 1000; ++i) {
      RfrMeasurement g = imu(MEAS_GYROSCOPE, 0.0f, 0.0f, 0.0f);
      RfrMeasurement a = imu(MEAS_ACCELERATION, 0.0f, 0.0f, 29.0f);
      push(&g);
      MEASURE(SUPERVISOR, rfr_estimator_push_measurement(&a));
    }
    rfr_estimator_step(&state, 2100);
    check(is_fin(state.position.z) && is_fin(state.velocity.z), "29 G for 1 s: the estimate stays finite (MEKF supervisor)");
  }
  RfrState bad = state;
  bad.velocity.x = __builtin_nanf("");
  for (uint32_t t = 3002; t < 3400; ++t) rfr_controller_step(&control, &sp, &sensors, &bad, t);
  check(control.thrust_si == 0.0f && control.torque[0] == 0.0f,
        "NaN state: zero thrust after the hold time");
  rfr_controller_step(0, &sp, &sensors, &state, 3400);
  rfr_controller_step(&control, 0, &sensors, &state, 3402);
  rfr_estimator_step(0, 3402);
  check(!rfr_estimator_push_measurement(0) && control.thrust_si == 0.0f,
        "null pointers: no-op or zero thrust");

  glue_tests();

  semihost_puts("peak stack (bytes, painted):\n");
  for (int i = 0; i < n_stacks; ++i) {
    semihost_puts("  ");
    semihost_puts(stacks[i].name);
    semihost_puts(" ");
    put_u(stacks[i].bytes);
    semihost_puts("\n");
  }
  uint32_t worst = 0;
  int budget_ok = 1;
  for (int i = 0; i < n_stacks; ++i) {
    if (stacks[i].bytes > worst) worst = stacks[i].bytes;
    int known_over = strcmp(stacks[i].name, SUPERVISOR) == 0;
    uint32_t limit = known_over ? STABILIZER_STACK : STACK_BUDGET;
    if (stacks[i].bytes > limit) {
      semihost_puts("  over budget: ");
      semihost_puts(stacks[i].name);
      semihost_puts("\n");
      budget_ok = 0;
    }
  }
  check(worst < PAINT_WORDS * 4u, "stack measurement inside the painted area");
  check(budget_ok, "every call within 1 KB of stack (a supervisor re-init within 1.8 KB)");

  put_u((uint32_t)passed);
  semihost_puts(" passed, ");
  put_u((uint32_t)failed);
  semihost_puts(" failed\n");
  return failed == 0 ? 0 : 1;
}
