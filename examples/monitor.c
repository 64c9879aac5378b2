/* A C integrator of the clfcert runtime monitor (include/clfcert_monitor.h).
 *
 * Usage: monitor IMAGE CERTIFICATE MODEL PATH [PUBLIC_KEY]          closed loop on the path
 *        monitor IMAGE CERTIFICATE MODEL PATH PUBLIC_KEY replay < LINES
 *
 * PUBLIC_KEY is the audit station's image key (`clfcert-monitor keygen image`): with it the
 * image must carry the station's signature.
 *
 * Builds a monitor from a monitor image (`clfcert monitor-image` writes it after a full
 * audit) and the files it binds. The closed loop drives the kinematic error model of the
 * car along the path for 4 s at 100 Hz, the path's curvature at the foot point read from
 * the monitor (clfcert_monitor_path_curvature), with a steering source that proposes full
 * left lock every other step and the curvature feedforward otherwise; every command goes
 * through clfcert_monitor_check and the decided steering is applied. It also exercises the
 * error paths (NULL arguments, a file that does not exist). Exit status 0 only when every
 * call behaved as the ABI documents, the monitor intervened, and no Emergency was needed.
 *
 * The loop also feeds the monitor's steering feedback: the angle applied (here the decided
 * one, exactly) and the echo of the last command applied (the decision's `command`). After
 * the loop it checks that an Emergency latches until a reset and that a session id is used
 * once.
 *
 * "replay" reads lines "d theta speed kappa t u" from stdin and prints each decision
 * (verdict reason proof steer, the steering with 17 digits), resetting the monitor after an
 * Emergency (an operator's reset): the same input gives the same lines on every platform
 * (scripts/aarch64.sh compares x86-64 with aarch64 under qemu).
 *
 * Build (what tests/ffi.rs runs; the library needs nothing but libc and libm):
 *   cargo build --release -p clfcert-monitor
 *   cc -std=c99 -Iinclude examples/monitor.c target/release/libclfcert_monitor.a \
 *      -lpthread -ldl -lm -o monitor
 */
#include "clfcert_monitor.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static int failures = 0;

static void expect(int ok, const char *what) {
  if (!ok) {
    fprintf(stderr, "FAILED: %s\n", what);
    failures++;
  }
}

static void print_error(const char *what, ClfcertStatus status) {
  char buf[512];
  clfcert_last_error(buf, sizeof buf);
  fprintf(stderr, "%s: %s: %s\n", what, clfcert_status_name(status), buf);
}

/* A measurement with no error bounds of its own (the configured ones apply) and no
 * steering feedback. */
static ClfcertMeasurement measurement(double d, double theta, double speed, double kappa,
                                      double t) {
  ClfcertMeasurement m;
  memset(&m, 0, sizeof m);
  m.d = d;
  m.theta = theta;
  m.speed = speed;
  m.kappa = kappa;
  m.t = t;
  m.steer = NAN;
  return m;
}

static int replay(ClfcertMonitor *m) {
  double d, theta, speed, kappa, t, u;
  while (scanf("%lf %lf %lf %lf %lf %lf", &d, &theta, &speed, &kappa, &t, &u) == 6) {
    ClfcertMeasurement meas = measurement(d, theta, speed, kappa, t);
    ClfcertDecision dec;
    ClfcertStatus s = clfcert_monitor_check(m, &meas, u, &dec);
    if (s != CLFCERT_STATUS_OK) {
      print_error("clfcert_monitor_check", s);
      return 1;
    }
    printf("%u %u %u %.17g\n", dec.verdict, dec.reason, dec.proof, dec.steer);
    if (dec.verdict == 2 && clfcert_monitor_reset(m) != CLFCERT_STATUS_OK) {
      return 1;
    }
  }
  return 0;
}

int main(int argc, char **argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: %s IMAGE CERTIFICATE MODEL PATH [PUBLIC_KEY [replay]]\n", argv[0]);
    return 64;
  }
  const char *key = argc > 5 ? argv[5] : NULL;

  /* Error paths: NULL out, NULL image, a missing file. */
  ClfcertMonitor *m = NULL;
  expect(clfcert_monitor_new(argv[1], argv[2], argv[3], argv[4], NULL, key, NULL) ==
             CLFCERT_STATUS_NULL_POINTER,
         "NULL out is refused");
  expect(clfcert_monitor_new(NULL, argv[2], argv[3], argv[4], NULL, key, &m) ==
             CLFCERT_STATUS_NULL_POINTER && m == NULL,
         "NULL image is refused and out is untouched");
  ClfcertStatus s =
      clfcert_monitor_new("/nonexistent/image.json", argv[2], argv[3], argv[4], NULL, key, &m);
  expect(s == CLFCERT_STATUS_BAD_INPUT && m == NULL, "a missing image is BAD_INPUT");
  char msg[256];
  size_t n = clfcert_last_error(msg, sizeof msg);
  expect(n > 0 && strstr(msg, "nonexistent") != NULL, "the error names the file");
  expect(strcmp(clfcert_status_name(CLFCERT_STATUS_INVALID_CERTIFICATE),
                "invalid_certificate") == 0,
         "status names are stable");
  expect(strcmp(clfcert_status_name(999), "unknown") == 0, "unknown status name");
  /* Truncation: a 1-byte buffer gets just the NUL; the full length is still returned. */
  char tiny[1] = {'x'};
  expect(clfcert_last_error(tiny, 1) == n && tiny[0] == 0, "truncated to the NUL");
  expect(clfcert_last_error(NULL, 0) == n, "length without a buffer");

  s = clfcert_monitor_new(argv[1], argv[2], argv[3], argv[4], NULL, key, &m);
  if (s != CLFCERT_STATUS_OK) {
    print_error("clfcert_monitor_new", s);
    return 1;
  }
  if (argc > 6 && strcmp(argv[6], "replay") == 0) {
    int r = replay(m);
    clfcert_monitor_free(m);
    return r;
  }
  double level = 0.0;
  expect(clfcert_monitor_level(m, &level) == CLFCERT_STATUS_OK && level > 0.0,
         "the level is positive");
  expect(clfcert_monitor_level(NULL, &level) == CLFCERT_STATUS_NULL_POINTER,
         "NULL handle is refused");

  /* Closed loop along the path: v = 0.5 m/s, L = 0.3 m, start near the path. */
  const double v = 0.5, wheelbase = 0.3, dt = 0.01, lock = 0.7853981633974483;
  double arc = 0.0, d = 0.02, theta = 0.0, t = 0.0, applied_steer = NAN;
  uint64_t applied = 0;
  int counts[3] = {0, 0, 0};
  for (int k = 0; k < 400; k++) {
    double kappa = 0.0;
    s = clfcert_monitor_path_curvature(m, arc, &kappa);
    if (s != CLFCERT_STATUS_OK) {
      print_error("clfcert_monitor_path_curvature", s);
      failures++;
      break;
    }
    ClfcertMeasurement meas = measurement(d, theta, v, kappa, t);
    meas.steer = applied_steer; /* the servo's position sensor: exact here */
    meas.applied = applied;     /* the drive controller's echo */
    /* Full left lock every other step, else the curvature feedforward. */
    double proposed = (k % 2 == 0) ? lock : atan(wheelbase * kappa);
    ClfcertDecision dec;
    memset(&dec, 0xff, sizeof dec);
    s = clfcert_monitor_check(m, &meas, proposed, &dec);
    if (s != CLFCERT_STATUS_OK) {
      print_error("clfcert_monitor_check", s);
      failures++;
      break;
    }
    expect(dec.verdict <= 2, "verdict in range");
    counts[dec.verdict]++;
    expect(fabs(dec.steer) <= lock, "steering within the lock");
    expect((dec.verdict == 2) == (dec.command == 0), "a command number unless an emergency");
    applied = dec.command;
    applied_steer = dec.steer;
    /* 10 substeps of the error dynamics along the path, its curvature at the foot point. */
    for (int j = 0; j < 10; j++) {
      double h = dt / 10.0, k_s = 0.0;
      clfcert_monitor_path_curvature(m, arc, &k_s);
      double along = v * cos(theta) / (1.0 - d * k_s);
      double dd = v * sin(theta);
      double dth = v * tan(dec.steer) / wheelbase - k_s * along;
      arc += h * along;
      d += h * dd;
      theta += h * dth;
    }
    t += dt;
  }
  printf("accept %d veto %d emergency %d final s %.3f d %.4f theta %.4f level %.6f\n",
         counts[0], counts[1], counts[2], arc, d, theta, level);
  expect(counts[1] > 0, "the faulty steering is vetoed");
  expect(counts[0] > 0, "the monitor does not veto everything");
  expect(counts[2] == 0, "no emergency on the curved path");
  expect(fabs(d) < 0.8 && fabs(theta) < 0.8, "the state stays in the region");

  /* NaN in, a decision out (emergency), never an error status. */
  ClfcertMeasurement bad = measurement(NAN, 0.0, v, 0.25, t + dt);
  ClfcertDecision dec;
  expect(clfcert_monitor_check(m, &bad, 0.0, &dec) == CLFCERT_STATUS_OK && dec.verdict == 2,
         "NaN measurement gives an emergency");
  /* The Emergency latches until a reset (reason 12, latched). */
  ClfcertMeasurement good = measurement(0.0, 0.0, v, 0.25, t + 2 * dt);
  expect(clfcert_monitor_check(m, &good, 0.0, &dec) == CLFCERT_STATUS_OK && dec.verdict == 2 &&
             dec.reason == 12,
         "the emergency latches");
  expect(clfcert_monitor_reset(m) == CLFCERT_STATUS_OK, "reset");
  good.t += dt;
  expect(clfcert_monitor_check(m, &good, 0.0, &dec) == CLFCERT_STATUS_OK && dec.verdict != 2,
         "after a reset the monitor decides again");
  /* A reset keeps the clock: an older measurement is stale (reason 6). */
  expect(clfcert_monitor_reset(m) == CLFCERT_STATUS_OK, "reset");
  ClfcertMeasurement old = measurement(0.0, 0.0, v, 0.25, 0.5);
  expect(clfcert_monitor_check(m, &old, 0.0, &dec) == CLFCERT_STATUS_OK && dec.reason == 6,
         "time never goes back across a reset");
  /* A new session lets the clock start again; its id is used once. */
  expect(clfcert_monitor_new_session(m, 0) == CLFCERT_STATUS_SESSION_REUSED,
         "the current session's id is refused");
  expect(clfcert_monitor_new_session(m, 1) == CLFCERT_STATUS_OK, "a new session");
  expect(clfcert_monitor_check(m, &old, 0.0, &dec) == CLFCERT_STATUS_OK && dec.verdict != 2,
         "in the new session the clock starts again");
  expect(clfcert_monitor_check(m, NULL, 0.0, &dec) == CLFCERT_STATUS_NULL_POINTER,
         "NULL measurement is refused");
  clfcert_last_error(msg, sizeof msg);
  expect(strstr(msg, "NULL") != NULL, "a NULL argument sets the message");
  double k_nan = 0.0;
  expect(clfcert_monitor_path_curvature(m, NAN, &k_nan) == CLFCERT_STATUS_BAD_INPUT,
         "a NaN arc length is refused");
  expect(clfcert_monitor_new_session(NULL, 2) == CLFCERT_STATUS_NULL_POINTER,
         "NULL handle is refused");
  clfcert_monitor_free(m);
  clfcert_monitor_free(NULL);

  if (failures != 0) {
    fprintf(stderr, "%d failure(s)\n", failures);
    return 1;
  }
  printf("ok\n");
  return 0;
}
