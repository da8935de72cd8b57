/* usde rt-bench over the C ABI: the same benchmark as `usde rt-bench`, written in C the way a
 * drive integrator's control task is, so that what it times is `usde_controller_step` as C
 * calls it. A thread at a fixed rate asks for SCHED_FIFO and locked memory (and says when it
 * was refused), sleeps to absolute deadlines with clock_nanosleep(TIMER_ABSTIME), and records
 * per tick the step's own cost, the wake-up latency (woke minus deadline) and the period
 * between wake-ups. The step gets the measured interval since the last wake-up as its dt. The
 * measured state follows the same synthetic motion as `usde rt-bench`
 * (a 0.5 rad sine per joint, tracked 0.01 rad off), percentiles are nearest-rank, a tick
 * overruns when its torque is out more than a budget (one period) after its deadline, and
 * deadlines a late tick ran past are skipped and counted as missed.
 *
 *   cargo build -p usde-ffi --release
 *   gcc -std=c11 -O2 examples/c/rt_bench.c -Icrates/ffi/include -Ltarget/release -lusde_ffi \
 *       -Wl,-rpath,$PWD/target/release -lpthread -lm -o rt_bench
 *   ./rt_bench [scara|FILE.urdf] [usde|mude|ndo|gmo|pd] [ticks] [rate_hz]
 *
 * (e.g. `./rt_bench models/panda-like.urdf mude 600000 1000`). Allocations are not counted
 * here (C sees no allocator of Rust's); `usde rt-bench` counts them.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "usde.h"

typedef struct {
  usde_controller *ctl;
  size_t dof;
  long ticks, warmup;
  uint64_t period_ns, budget_ns;
  uint64_t *step, *latency, *period;
  uint64_t missed, rejected;
  int fifo_error; /* 0: granted; else the errno of pthread_setschedparam */
} bench;

static uint64_t now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static void sleep_until(uint64_t t) {
  struct timespec ts = {(time_t)(t / 1000000000u), (long)(t % 1000000000u)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
  }
}

static void *run(void *arg) {
  bench *b = arg;
  struct sched_param sp = {.sched_priority = 80};
  b->fifo_error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  double q[10], qd[10], q_d[10], qd_d[10], qdd_d[10], tau[10];
  double dt = (double)b->period_ns * 1e-9;
  uint64_t deadline = now_ns() + b->period_ns, last = deadline - b->period_ns;
  for (long n = 0; n < b->warmup + b->ticks; ++n) {
    sleep_until(deadline);
    uint64_t woke = now_ns();
    double t = (double)n * dt;
    for (size_t j = 0; j < b->dof; ++j) {
      double s = sin(t + (double)j), c = cos(t + (double)j);
      q_d[j] = 0.5 * s;
      qd_d[j] = 0.5 * c;
      qdd_d[j] = -0.5 * s;
      q[j] = q_d[j] - 0.01 * c;
      qd[j] = qd_d[j] + 0.01 * s;
    }
    usde_status status;
    double measured = (double)(woke - last) * 1e-9; /* the interval since the last wake-up */
    uint64_t start = now_ns();
    usde_result r = usde_controller_step(b->ctl, q, qd, measured, NULL, q_d, qd_d, qdd_d, tau, &status);
    uint64_t end = now_ns();
    if (r != USDE_RESULT_OK || status.code != USDE_STATUS_CODE_OK) b->rejected++;
    long i = n - b->warmup;
    if (i >= 0) {
      b->step[i] = end - start;
      b->latency[i] = woke > deadline ? woke - deadline : 0;
      b->period[i] = woke - last;
    }
    last = woke;
    deadline += b->period_ns;
    uint64_t after = now_ns();
    if (after > deadline) {
      uint64_t behind = (after - deadline + b->period_ns - 1) / b->period_ns;
      deadline += behind * b->period_ns;
      if (i >= 0) b->missed += behind;
    }
  }
  return NULL;
}

static int by_value(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return (x > y) - (x < y);
}

/* Nearest rank: the smallest value with at least a fraction p of the values at or below. */
static uint64_t rank(const uint64_t *sorted, long n, double p) {
  long k = (long)ceil(p * (double)n);
  if (k < 1) k = 1;
  if (k > n) k = n;
  return sorted[k - 1];
}

static void row(const char *name, uint64_t *v, long n) {
  double mean = 0.0;
  for (long i = 0; i < n; ++i) mean += (double)v[i];
  mean /= (double)n;
  qsort(v, (size_t)n, sizeof *v, by_value);
  printf("| %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", name, v[0] / 1e3, mean / 1e3,
         rank(v, n, 0.5) / 1e3, rank(v, n, 0.99) / 1e3, rank(v, n, 0.999) / 1e3,
         rank(v, n, 0.9999) / 1e3, v[n - 1] / 1e3);
}

static int check(usde_result r, const char *what) {
  if (r != USDE_RESULT_OK) {
    char msg[512];
    usde_last_error(msg, sizeof msg);
    fprintf(stderr, "error: %s: %s\n", what, msg);
    return 1;
  }
  return 0;
}

int main(int argc, char **argv) {
  const char *arm_name = argc > 1 ? argv[1] : "scara";
  const char *kind = argc > 2 ? argv[2] : "usde";
  long ticks = argc > 3 ? atol(argv[3]) : 600000;
  double rate = argc > 4 ? atof(argv[4]) : 1000.0;
  if (ticks < 1 || !(rate > 0.0 && rate <= 1e6)) {
    fprintf(stderr, "usage: %s [scara|FILE.urdf] [usde|mude|ndo|gmo|pd] [ticks >= 1] [rate_hz in (0, 1e6]]\n", argv[0]);
    return 2;
  }
  const char *kinds[] = {"usde", "mude", "ndo", "gmo", "pd"};
  const usde_estimator values[] = {USDE_ESTIMATOR_USDE, USDE_ESTIMATOR_MUDE, USDE_ESTIMATOR_NDO,
                                   USDE_ESTIMATOR_GMO, USDE_ESTIMATOR_PD};
  int k = -1;
  for (int i = 0; i < 5; ++i)
    if (strcmp(kind, kinds[i]) == 0) k = i;
  if (k < 0) {
    fprintf(stderr, "error: estimator `%s`: expected usde, mude, ndo, gmo or pd\n", kind);
    return 2;
  }

  usde_arm *arm = NULL;
  if (strcmp(arm_name, "scara") == 0) {
    if (check(usde_arm_new_scara(&arm), "usde_arm_new_scara")) return 1;
  } else if (check(usde_arm_new_urdf(arm_name, NULL, NULL, &arm), arm_name)) {
    return 1;
  }
  bench b;
  memset(&b, 0, sizeof b);
  usde_arm_dof(arm, &b.dof);
  if (b.dof > 10) return 1;
  usde_controller_config cfg;
  usde_controller_config_default(values[k], &cfg);
  b.period_ns = (uint64_t)llround(1e9 / rate);
  if (b.period_ns == 0) b.period_ns = 1;
  b.budget_ns = b.period_ns;
  cfg.period = (double)b.period_ns * 1e-9;
  if (check(usde_controller_new(arm, &cfg, &b.ctl), "usde_controller_new")) return 1;
  usde_arm_free(arm);

  b.ticks = ticks;
  b.warmup = 1000;
  b.step = calloc((size_t)ticks, sizeof *b.step);
  b.latency = calloc((size_t)ticks, sizeof *b.latency);
  b.period = calloc((size_t)ticks, sizeof *b.period);
  if (!b.step || !b.latency || !b.period) return 1;
  int locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : errno;

  pthread_t thread;
  if (pthread_create(&thread, NULL, run, &b) != 0) return 1;
  pthread_join(thread, NULL);

  uint64_t overruns = 0, streak = 0, longest = 0;
  for (long i = 0; i < ticks; ++i) {
    if (b.latency[i] + b.step[i] > b.budget_ns) {
      overruns++;
      streak++;
      if (streak > longest) longest = streak;
    } else {
      streak = 0;
    }
  }
  printf("# rt-bench over the C ABI: %s on %s (%zu joints)\n\n", kind, arm_name, b.dof);
  printf("%ld ticks at %g Hz after %ld warm-up ticks; budget %.2f us after each deadline.\n\n",
         ticks, rate, b.warmup, b.budget_ns / 1e3);
  printf("- SCHED_FIFO: %s\n", b.fifo_error == 0 ? "granted (80)" : strerror(b.fifo_error));
  printf("- mlockall: %s\n\n", locked == 0 ? "granted" : strerror(locked));
  printf("| us | min | mean | p50 | p99 | p99.9 | p99.99 | max |\n|---|---|---|---|---|---|---|---|\n");
  row("step (usde_controller_step)", b.step, ticks);
  row("wake-up latency (the machine's)", b.latency, ticks);
  row("period between wake-ups", b.period, ticks);
  printf("\nOverruns of the budget: %llu (longest streak %llu); deadlines missed: %llu; rejected ticks: %llu.\n",
         (unsigned long long)overruns, (unsigned long long)longest, (unsigned long long)b.missed,
         (unsigned long long)b.rejected);
  usde_controller_free(b.ctl);
  free(b.step);
  free(b.latency);
  free(b.period);
  return b.rejected == 0 ? 0 : 1;
}
