/* Hand guiding without a force/torque sensor, over usde's C ABI: the Panda-like arm's GMO with
 * controller (23) estimates the tool wrench each tick (usde_controller_wrench_at), and the
 * admittance (usde_guide_step) turns it into the joint reference the controller tracks. The
 * "robot" is the arm's own rigid-body dynamics (usde_arm_dynamics) with a hand pushing the tool
 * (J^T F on the joints, usde_arm_jacobian): 12 N towards the base for a second, then nobody.
 * Prints the tool's speed against the admittance law's and its drift after the push; exits 1 if
 * they are off (more than 10 % from the law, more than 1 mm/s of drift).
 *
 *   gcc -std=c11 examples/c/hand_guiding.c -Icrates/ffi/include -Ltarget/release -lusde_ffi \
 *       -Wl,-rpath,$PWD/target/release -lm -o hand_guiding && ./hand_guiding models/panda-like.urdf
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "usde.h"

#define N 7

static int check(usde_result r, const char *what) {
  if (r != USDE_RESULT_OK) {
    char msg[512];
    usde_last_error(msg, sizeof msg);
    fprintf(stderr, "%s: %s\n", what, msg);
    return 1;
  }
  return 0;
}

/* Solves m x = b in place (m symmetric positive definite, row-major) by Cholesky. */
static int solve(double m[N * N], double b[N]) {
  for (int j = 0; j < N; ++j) {
    for (int k = 0; k < j; ++k) m[j * N + j] -= m[j * N + k] * m[j * N + k];
    if (m[j * N + j] <= 0.0) return 1;
    m[j * N + j] = sqrt(m[j * N + j]);
    for (int i = j + 1; i < N; ++i) {
      for (int k = 0; k < j; ++k) m[i * N + j] -= m[i * N + k] * m[j * N + k];
      m[i * N + j] /= m[j * N + j];
    }
  }
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < i; ++k) b[i] -= m[i * N + k] * b[k];
    b[i] /= m[i * N + i];
  }
  for (int i = N - 1; i >= 0; --i) {
    for (int k = i + 1; k < N; ++k) b[i] -= m[k * N + i] * b[k];
    b[i] /= m[i * N + i];
  }
  return 0;
}

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "models/panda-like.urdf";
  usde_arm *arm = NULL;
  if (check(usde_arm_new_urdf(path, NULL, NULL, &arm), "usde_arm_new_urdf")) return 1;
  usde_controller_config cfg;
  usde_controller_config_default(USDE_ESTIMATOR_GMO, &cfg);
  double eta[N];
  for (int j = 0; j < N; ++j) eta[j] = 10.0;
  cfg.eta = eta;
  usde_controller *ctl = NULL;
  if (check(usde_controller_new(arm, &cfg, &ctl), "usde_controller_new")) return 1;
  const double offset[3] = {0.0, 0.0, 0.1};
  usde_point tool;
  if (check(usde_arm_point(arm, "flange", offset, &tool), "usde_arm_point")) return 1;
  if (check(usde_controller_wrench_at(ctl, arm, &tool, USDE_FRAME_WORLD), "wrench_at")) return 1;
  double q[N] = {0.0, 0.3, 0.0, -1.6, 0.0, 1.6, 0.0}, qd[N] = {0}, tau[N];
  usde_admittance adm;
  usde_admittance_default(&adm);
  usde_guide *guide = NULL;
  if (check(usde_guide_new(arm, &tool, &adm, q, &guide), "usde_guide_new")) return 1;
  double q_d[N], qd_d[N] = {0}, qdd_d[N] = {0};
  memcpy(q_d, q, sizeof q);
  const double hand[6] = {-12.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  double pushed_speed = 0.0, travel[3] = {0.0, 0.0, 0.0};
  for (int tick = 0; tick < 3000; ++tick) {
    double t = tick * 1e-3;
    /* Every tick: the controller on the guide's reference, then the guide on the wrench. */
    usde_status status;
    if (check(usde_controller_step(ctl, q, qd, 1e-3, NULL, q_d, qd_d, qdd_d, tau, &status), "step"))
      return 1;
    if (status.code != USDE_STATUS_CODE_OK) {
      fprintf(stderr, "sample rejected at t = %g s\n", t);
      return 1;
    }
    usde_wrench w;
    if (check(usde_controller_wrench(ctl, &w), "usde_controller_wrench")) return 1;
    if (check(usde_guide_step(guide, &w, 1e-3, q_d, qd_d, qdd_d), "usde_guide_step")) return 1;

    /* Your robot goes here; this one is the arm's own dynamics, pushed at the tool. */
    double j[6 * N], m[N * N], c[N * N], g[N], zeros[N] = {0}, rhs[N], v[3] = {0, 0, 0};
    if (check(usde_arm_jacobian(arm, &tool, q, j), "usde_arm_jacobian")) return 1;
    if (check(usde_arm_dynamics(arm, q, qd, zeros, m, c, g, NULL), "usde_arm_dynamics")) return 1;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < N; ++k) v[r] += j[r * N + k] * qd[k];
    if (t >= 0.8 && t < 1.0) pushed_speed = v[0];
    if (tick >= 2000)
      for (int r = 0; r < 3; ++r) travel[r] += v[r] * 1e-3;
    for (int i = 0; i < N; ++i) {
      rhs[i] = tau[i] - g[i];
      for (int k = 0; k < N; ++k) rhs[i] -= c[i * N + k] * qd[k];
      if (t < 1.0)
        for (int r = 0; r < 6; ++r) rhs[i] += j[r * N + i] * hand[r];
    }
    if (solve(m, rhs)) {
      fprintf(stderr, "M is not positive definite\n");
      return 1;
    }
    for (int i = 0; i < N; ++i) {
      qd[i] += rhs[i] * 1e-3;
      q[i] += qd[i] * 1e-3;
    }
  }
  double law = -(12.0 - adm.dead_band[0]) / adm.damping[0];
  double drift = sqrt(travel[0] * travel[0] + travel[1] * travel[1] + travel[2] * travel[2]);
  printf("pushed with 12 N: the tool moved at %.1f mm/s (the law: %.1f mm/s); then nobody "
         "pushing: it drifted %.3f mm/s\n", pushed_speed * 1e3, law * 1e3, drift * 1e3);
  usde_guide_free(guide);
  usde_controller_free(ctl);
  usde_arm_free(arm);
  return fabs(pushed_speed - law) < 0.1 * fabs(law) && drift < 1e-3 ? 0 : 1;
}
