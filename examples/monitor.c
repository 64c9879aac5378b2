/* A C integrator of the clfcert runtime monitor (include/clfcert.h).
 *
 * Usage: monitor CERTIFICATE MODEL VEHICLE [PATH]
 *
 * Builds a monitor from a (mission) certificate, then drives a kinematic error model of
 * the car for 4 s at 100 Hz with a faulty steering source that always proposes full left
 * lock; every command goes through clfcert_monitor_check and the decided steering is
 * applied. It also exercises the error paths (NULL arguments, a certificate that does
 * not exist) and prints one line per decision kind. Exit status 0 only when every call
 * behaved as the ABI documents and the monitor intervened.
 *
 * Built and run by tests/ffi.rs:
 *   cc -std=c99 -Iinclude examples/monitor.c target/release/libclfcert.a -lz3 -lmpfr \
 *      -lgmp -lstdc++ -lpthread -ldl -lm
 */
#include "clfcert.h"

#include <math.h>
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

int main(int argc, char **argv) {
  if (argc < 4) {
    fprintf(stderr, "usage: %s CERTIFICATE MODEL VEHICLE [PATH]\n", argv[0]);
    return 64;
  }
  const char *path = argc > 4 ? argv[4] : NULL;

  /* Error paths: NULL out, NULL certificate, a missing file. */
  ClfcertMonitor *m = NULL;
  expect(clfcert_monitor_new(argv[1], argv[2], argv[3], path, NULL, NULL) ==
             CLFCERT_STATUS_NULL_POINTER,
         "NULL out is refused");
  expect(clfcert_monitor_new(NULL, argv[2], argv[3], path, NULL, &m) ==
             CLFCERT_STATUS_NULL_POINTER && m == NULL,
         "NULL certificate is refused and out is untouched");
  ClfcertStatus s = clfcert_monitor_new("/nonexistent/cert.json", argv[2], argv[3],
                                        path, NULL, &m);
  expect(s == CLFCERT_STATUS_BAD_INPUT && m == NULL, "a missing certificate is BAD_INPUT");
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

  s = clfcert_monitor_new(argv[1], argv[2], argv[3], path, NULL, &m);
  if (s != CLFCERT_STATUS_OK) {
    print_error("clfcert_monitor_new", s);
    return 1;
  }
  double level = 0.0;
  expect(clfcert_monitor_level(m, &level) == CLFCERT_STATUS_OK && level > 0.0,
         "the level is positive");
  expect(clfcert_monitor_level(NULL, &level) == CLFCERT_STATUS_NULL_POINTER,
         "NULL handle is refused");

  /* Closed loop: straight path, v = 0.5 m/s, L = 0.3 m, start on the path. */
  const double v = 0.5, wheelbase = 0.3, dt = 0.01, lock = 0.7853981633974483;
  double d = 0.02, theta = 0.0, t = 0.0;
  int counts[3] = {0, 0, 0};
  for (int k = 0; k < 400; k++) {
    ClfcertMeasurement meas = {d, theta, v, 0.0, t, 0.0, 0.0};
    ClfcertDecision dec;
    memset(&dec, 0xff, sizeof dec);
    s = clfcert_monitor_check(m, &meas, lock, &dec);
    if (s != CLFCERT_STATUS_OK) {
      print_error("clfcert_monitor_check", s);
      failures++;
      break;
    }
    expect(dec.verdict <= 2, "verdict in range");
    counts[dec.verdict]++;
    expect(fabs(dec.steer) <= lock, "steering within the lock");
    /* Integrate 10 substeps of the error dynamics on a straight path. */
    for (int j = 0; j < 10; j++) {
      double h = dt / 10.0;
      double dd = v * sin(theta), dth = v * tan(dec.steer) / wheelbase;
      d += h * dd;
      theta += h * dth;
    }
    t += dt;
  }
  printf("accept %d veto %d emergency %d final d %.4f theta %.4f level %.6f\n", counts[0],
         counts[1], counts[2], d, theta, level);
  expect(counts[1] + counts[2] > 0, "the faulty source is vetoed");
  expect(counts[0] > 0, "the monitor does not veto everything");
  expect(fabs(d) < 0.8 && fabs(theta) < 0.8, "the state stays in the region");

  /* NaN in, a decision out (emergency), never an error status. */
  ClfcertMeasurement bad = {NAN, 0.0, v, 0.0, t + dt, 0.0, 0.0};
  ClfcertDecision dec;
  expect(clfcert_monitor_check(m, &bad, 0.0, &dec) == CLFCERT_STATUS_OK && dec.verdict == 2,
         "NaN measurement gives an emergency");
  expect(clfcert_monitor_check(m, NULL, 0.0, &dec) == CLFCERT_STATUS_NULL_POINTER,
         "NULL measurement is refused");
  clfcert_last_error(msg, sizeof msg);
  expect(strstr(msg, "NULL") != NULL, "a NULL argument sets the message");
  expect(clfcert_monitor_reset(m) == CLFCERT_STATUS_OK, "reset");
  clfcert_monitor_free(m);
  clfcert_monitor_free(NULL);

  if (failures != 0) {
    fprintf(stderr, "%d failure(s)\n", failures);
    return 1;
  }
  printf("ok\n");
  return 0;
}
