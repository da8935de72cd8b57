/* The USDE in a C control loop, on the paper's SCARA: torque limits, a measured (jittering)
 * period, the drive's applied-torque report every third tick, and one corrupted encoder
 * reading. Prints "tick bits(tau1) bits(tau2) status" per tick (each torque's IEEE 754 bits in
 * hex), so that .ci/run can compare it bit for bit with the Rust loop on the same inputs
 * (crates/ffi/examples/reference.rs); a summary goes to stderr.
 *
 *   cargo build -p usde-ffi --release
 *   gcc -std=c11 -ffp-contract=off examples/c/scara_loop.c -Icrates/ffi/include \
 *       -Ltarget/release -lusde_ffi -Wl,-rpath,$PWD/target/release -lm -o scara_loop
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "usde.h"

static unsigned long long bits(double x) {
  uint64_t b;
  memcpy(&b, &x, sizeof b);
  return (unsigned long long)b;
}

static int check(usde_result r, const char *what) {
  if (r != USDE_RESULT_OK) {
    char msg[256];
    usde_last_error(msg, sizeof msg);
    fprintf(stderr, "error: %s: %s (code %d)\n", what, msg, (int)r);
    return 1;
  }
  return 0;
}

int main(void) {
  usde_arm *arm = NULL;
  usde_controller *ctl = NULL;
  if (check(usde_arm_new_scara(&arm), "usde_arm_new_scara")) return 1;

  usde_controller_config cfg;
  usde_controller_config_default(USDE_ESTIMATOR_USDE, &cfg);
  const double limits[2] = {12.0, 12.0};
  const double q_bounds[2] = {3.2, 3.2};
  const double gains[2] = {5.0, 5.0}; /* the paper's K (the default scales K by the inertia) */
  cfg.gains = gains;
  cfg.k = 0.02;
  cfg.period = 1e-3;
  cfg.torque_limits = limits;
  cfg.q_bounds = q_bounds;
  if (check(usde_controller_new(arm, &cfg, &ctl), "usde_controller_new")) return 1;
  usde_arm_free(arm); /* the controller keeps its own copy */

  double t = 0.0, tau[2] = {0.0, 0.0}, applied[2];
  for (int n = 0; n < 3000; ++n) {
    double dt = n == 0 ? 1e-3 : 1e-3 + 1e-4 * (double)((n * 7) % 5) - 2e-4;
    t += dt;
    double q[2] = {0.4 * t - 0.05 * t * t, 0.3 * t * t - 0.2 * t};
    double qd[2] = {0.4 - 0.1 * t, 0.6 * t - 0.2};
    /* the reference: the same motion, 0.01 rad ahead */
    const double q_d[2] = {q[0] + 0.01, q[1] + 0.01}, qd_d[2] = {qd[0], qd[1]};
    const double qdd_d[2] = {-0.1, 0.6};
    if (n == 1500) q[1] = NAN; /* a corrupted encoder reading */
    const double *report = NULL;
    if (n % 3 == 2) { /* the drive reports what it applied */
      applied[0] = tau[0] * 0.5;
      applied[1] = tau[1] * 0.5;
      report = applied;
    }
    usde_status status;
    if (check(usde_controller_step(ctl, q, qd, dt, report, q_d, qd_d, qdd_d, tau, &status),
              "usde_controller_step"))
      return 1;
    printf("%d %016llx %016llx %d\n", n, bits(tau[0]), bits(tau[1]), (int)status.code);
    if (status.code != USDE_STATUS_CODE_OK)
      fprintf(stderr, "tick %d: sample rejected (status %d, joint %u): torque held at [%g, %g]\n",
              n, (int)status.code, status.joint, tau[0], tau[1]);
  }
  double est[2];
  if (check(usde_controller_estimate(ctl, est), "usde_controller_estimate")) return 1;
  fprintf(stderr, "eps_hat = [%g, %g] N m after 3000 ticks\n", est[0], est[1]);
  usde_controller_free(ctl);
  return 0;
}
