// The two joint-space controllers of the seam (exc/control/controller.hpp):
//   JointTeleopController   — Section IV's joint teleoperation: one axis per joint. Open loop
//                             (the paper's linearised PWM, exc/control/joint_teleop.hpp, kDuty
//                             demands) or, selectable, closed loop: the axis asks for the joint
//                             velocity its linearised duty would give by Eq. (9),
//                             omega_d = a v_n(1) omega_m(theta), and the FF-PID velocity stage
//                             (Eq. 10-12) makes the duty (kVelocity demands).
//   VelocityCommandController — the task's or bench's joint velocity demands (ControllerCommand::
//                             omega) straight to the velocity stage: the paper's velocity-controller
//                             experiments (Table I).
// Limits are not applied here: the mode manager applies them once, for every controller.
// activate() / update(): allocation-, lock- and exception-free.
#pragma once

#include "exc/control/controller.hpp"
#include "exc/control/joint_teleop.hpp"
#include "exc/core/joint_model.hpp"

namespace exc::control {

class JointTeleopController final : public Controller {
 public:
  JointTeleopController(const core::JointModels& models, const JointTeleopSettings& s,
                        bool closed_loop) noexcept;

  void activate(const core::EstimatedState& estimate, std::int64_t time_ns) noexcept override;
  [[nodiscard]] ControlOutput update(const ControlInput& in) noexcept override;
  [[nodiscard]] const char* name() const noexcept override { return "joint teleop"; }
  /// Open loop: the linearised duty goes straight to the PWM stage (closed loop: velocities).
  [[nodiscard]] ControlChain output_chain() const noexcept override { return ControlChain::kDutyOrVelocity; }
  [[nodiscard]] bool closed_loop() const noexcept { return closed_loop_; }

 private:
  core::JointModels models_;
  JointTeleop linearisation_;  // its linearised_duty only: the limits are the mode manager's
  bool closed_loop_;
};

class VelocityCommandController final : public Controller {
 public:
  void activate(const core::EstimatedState& estimate, std::int64_t time_ns) noexcept override;
  [[nodiscard]] ControlOutput update(const ControlInput& in) noexcept override;
  [[nodiscard]] const char* name() const noexcept override { return "joint velocity"; }
};

}  // namespace exc::control
