// Pinocchio's timing of the calls usde benchmarks (crates/urdf/benches/dynamics.rs), on the same
// models and the same states: q_i = 0.1 i, q'_i = 0.2 - 0.05 i, q''_i = 0.3 (i from 1).
// Built and run by run.sh. By default header-only with -O3 -march=native, reading each model as
// the wheel's Python `pin` wrote it with saveToText (the native build cannot link the wheel's
// URDF parser: Eigen's alignment differs); with USDE_BENCH_WHEEL, against the wheel's compiled
// libraries, reading the URDF.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include <algorithm>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#ifdef USDE_BENCH_WHEEL
#include <pinocchio/parsers/urdf.hpp>
#else
#include <pinocchio/serialization.hpp>
#endif

using namespace pinocchio;

template <typename F> double time_ns(F f) {
  // Median of 31 batches, each long enough (about 20 ms) for the clock.
  const int batches = 31;
  double best[batches];
  long n = 1000;
  for (;;) {
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < n; ++i) f();
    double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (dt > 0.02) break;
    n *= 2;
  }
  for (int b = 0; b < batches; ++b) {
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < n; ++i) f();
    best[b] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / n * 1e9;
  }
  std::sort(best, best + batches);
  return best[batches / 2];
}

int main(int argc, char** argv) {
  for (int a = 1; a + 1 < argc; a += 2) {
    std::string name = argv[a], file = argv[a + 1];
    Model model;
#ifdef USDE_BENCH_WHEEL
    pinocchio::urdf::buildModel(file, model);
#else
    model.loadFromText(file);
#endif
    Data data(model);
    Eigen::VectorXd q(model.nq), v(model.nv), acc(model.nv);
    for (int i = 0; i < model.nv; ++i) {
      q[i] = 0.1 * (i + 1);
      v[i] = 0.2 - 0.05 * (i + 1);
      acc[i] = 0.3;
    }
    double t_m = time_ns([&] { crba(model, data, q); });
    double t_c = time_ns([&] { computeCoriolisMatrix(model, data, q, v); });
    double t_g = time_ns([&] { computeGeneralizedGravity(model, data, q); });
    double t_r = time_ns([&] { rnea(model, data, q, v, acc); });
    std::printf("%s/M (crba) %.0f ns\n%s/C (coriolis) %.0f ns\n%s/g (gravity) %.0f ns\n%s/rnea %.0f ns\n",
                name.c_str(), t_m, name.c_str(), t_c, name.c_str(), t_g, name.c_str(), t_r);
  }
  return 0;
}
