// A controller shaped like a ros2_control ControllerInterface (on_configure, update(time,
// period); no ROS dependency), running the MUDE with controller (23) on a URDF arm through
// usde's C ABI. The "hardware" below feeds the same inputs as examples/c, so that .ci/run can
// compare the torques bit for bit with the Rust loop (crates/ffi/examples/reference.rs).
//
// Build with CMake (examples/cpp/CMakeLists.txt, the README's snippet), or:
//   g++ -std=c++17 -ffp-contract=off examples/cpp/ros2_like_controller.cpp -Icrates/ffi/include
//       -Ltarget/release -lusde_ffi -Wl,-rpath,$PWD/target/release -o ros2_like_controller
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "usde.h"

namespace {

struct ArmDeleter {
  void operator()(usde_arm *a) const { usde_arm_free(a); }
};
struct ControllerDeleter {
  void operator()(usde_controller *c) const { usde_controller_free(c); }
};

void check(usde_result r, const char *what) {
  if (r != USDE_RESULT_OK) {
    std::string msg(usde_last_error(nullptr, 0) + 1, '\0');
    usde_last_error(&msg[0], msg.size());
    throw std::runtime_error(std::string(what) + ": " + msg.c_str());
  }
}

// ros2_control's types, reduced to what a controller sees.
struct Time { double seconds; };
struct Duration { double seconds; };
enum class CallbackReturn { SUCCESS, ERROR };
enum class return_type { OK, ERROR };

// State and command interfaces, as a hardware interface would export them.
struct Interfaces {
  std::vector<double> position, velocity, effort_command;
};

// A state interface this controller exports (ros2_control's StateInterface: a prefix, a name
// and a value): the tool wrench as a force/torque sensor's, `<frame_id>/force.x` ... `torque.z`,
// the names semantic_components::ForceTorqueSensor reads.
struct StateInterface {
  std::string prefix, name;
  double value;
};

class UsdeController {
 public:
  UsdeController(std::string urdf, Interfaces &io) : urdf_(std::move(urdf)), io_(io) {}

  CallbackReturn on_configure() {
    try {
      usde_arm *arm = nullptr;
      check(usde_arm_new_urdf(urdf_.c_str(), nullptr, nullptr, &arm), "usde_arm_new_urdf");
      std::unique_ptr<usde_arm, ArmDeleter> owned(arm);
      check(usde_arm_dof(arm, &dof_), "usde_arm_dof");
      usde_controller_config cfg;
      check(usde_controller_config_default(USDE_ESTIMATOR_MUDE, &cfg), "config");
      limits_.assign(dof_, 0.0);
      limits_[0] = 50.0;
      if (dof_ > 1) limits_[1] = 30.0;
      gains_.assign(dof_, 5.0);  // K = 5 per joint (the default scales K by the arm's inertia)
      cfg.k = 0.02;
      cfg.period = 1e-3;
      cfg.gains = gains_.data();
      cfg.torque_limits = limits_.data();
      usde_controller *c = nullptr;
      check(usde_controller_new(arm, &cfg, &c), "usde_controller_new");
      controller_.reset(c);
      // The wrench at the tip (no link, no offset), from the estimator's external torque.
      usde_point tip;
      check(usde_arm_point(arm, nullptr, nullptr, &tip), "usde_arm_point");
      check(usde_controller_wrench_at(c, arm, &tip, USDE_FRAME_WORLD), "usde_controller_wrench_at");
      wrench_.clear();
      for (const char *axis : {"force.x", "force.y", "force.z", "torque.x", "torque.y", "torque.z"})
        wrench_.push_back(StateInterface{tip.frame_id, axis, 0.0});
      q_d_.assign(dof_, 0.0);
      qd_d_.assign(dof_, 0.0);
      qdd_d_.assign(dof_, 0.0);
      io_.effort_command.assign(dof_, 0.0);
      return CallbackReturn::SUCCESS;
    } catch (const std::exception &e) {
      std::fprintf(stderr, "on_configure: %s\n", e.what());
      return CallbackReturn::ERROR;
    }
  }

  // The reference to follow (a trajectory generator would set it).
  void set_reference(const std::vector<double> &q, const std::vector<double> &qd,
                     const std::vector<double> &qdd) {
    q_d_ = q;
    qd_d_ = qd;
    qdd_d_ = qdd;
  }

  // One real-time cycle: no allocation, no exception on the hot path.
  return_type update(const Time & /*time*/, const Duration &period) {
    usde_status status;
    usde_result r = usde_controller_step(controller_.get(), io_.position.data(),
                                         io_.velocity.data(), period.seconds, nullptr,
                                         q_d_.data(), qd_d_.data(), qdd_d_.data(),
                                         io_.effort_command.data(), &status);
    last_status_ = status.code;
    if (r != USDE_RESULT_OK) return return_type::ERROR;
    usde_wrench w;
    if (usde_controller_wrench(controller_.get(), &w) == USDE_RESULT_OK) {
      for (int k = 0; k < 3; ++k) {
        wrench_[k].value = w.force[k];
        wrench_[3 + k].value = w.torque[k];
      }
    }
    return return_type::OK;
  }

  // What a ControllerInterface exports for chained controllers (an admittance controller
  // reads these as its force/torque sensor).
  const std::vector<StateInterface> &export_state_interfaces() const { return wrench_; }

  usde_status_code last_status() const { return last_status_; }
  size_t dof() const { return dof_; }

 private:
  std::string urdf_;
  Interfaces &io_;
  size_t dof_ = 0;
  std::unique_ptr<usde_controller, ControllerDeleter> controller_;
  std::vector<double> limits_, gains_, q_d_, qd_d_, qdd_d_;
  std::vector<StateInterface> wrench_;
  usde_status_code last_status_ = USDE_STATUS_CODE_OK;
};

}  // namespace

int main(int argc, char **argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s ARM.urdf\n", argv[0]);
    return 2;
  }
  Interfaces io;
  UsdeController controller(argv[1], io);
  if (controller.on_configure() != CallbackReturn::SUCCESS) return 1;
  for (const auto &s : controller.export_state_interfaces())
    std::fprintf(stderr, "state interface %s/%s\n", s.prefix.c_str(), s.name.c_str());
  io.position.assign(controller.dof(), 0.0);
  io.velocity.assign(controller.dof(), 0.0);
  double t = 0.0;
  std::vector<double> q_d(controller.dof(), 0.0), qd_d(controller.dof(), 0.0);
  std::vector<double> qdd_d(controller.dof(), 0.0);
  for (int n = 0; n < 3000; ++n) {
    double dt = n == 0 ? 1e-3 : 1e-3 + 1e-4 * (double)((n * 7) % 5) - 2e-4;
    t += dt;
    io.position[0] = 0.4 * t - 0.05 * t * t;
    io.velocity[0] = 0.4 - 0.1 * t;
    if (controller.dof() > 1) {
      io.position[1] = 0.3 * t * t - 0.2 * t;
      io.velocity[1] = 0.6 * t - 0.2;
    }
    // the reference: the same motion, 0.01 rad ahead
    qdd_d[0] = -0.1;
    if (controller.dof() > 1) qdd_d[1] = 0.6;
    for (size_t j = 0; j < controller.dof(); ++j) {
      q_d[j] = io.position[j] + 0.01;
      qd_d[j] = io.velocity[j];
    }
    controller.set_reference(q_d, qd_d, qdd_d);
    if (n == 1500) io.position[0] = NAN;
    if (controller.update(Time{t}, Duration{dt}) != return_type::OK) return 1;
    std::printf("%d", n);
    for (double tau : io.effort_command) {
      std::uint64_t b;
      std::memcpy(&b, &tau, sizeof b);  // the IEEE 754 bits, for a bit-for-bit comparison
      std::printf(" %016llx", (unsigned long long)b);
    }
    std::printf(" %d", (int)controller.last_status());
    for (const auto &s : controller.export_state_interfaces()) {
      std::uint64_t b;
      std::memcpy(&b, &s.value, sizeof b);
      std::printf(" %016llx", (unsigned long long)b);
    }
    std::printf("\n");
  }
  return 0;
}
