// The skeleton law of docs/adding-a-controller.md: a cascaded PD with an integral of the
// position error, complete but minimal. Copy it, rename it, replace the control law.
// tests/test_skeleton_law.cpp flies it and holds this file to the contract the built-in laws pass.
#pragma once

#include <algorithm>
#include <span>
#include <string>

#include "dobibs/core/controller.hpp"
#include "skeleton_params.hpp"

namespace dobibs {

class SkeletonController final : public Controller {
 public:
  SkeletonController(const SkeletonParams& p, const RigidBodyModel& model) : p_(p), m_(model) {
    // One declaration each: names, sizes, units, offsets, trace channels.
    xi_ = state_.add<3>("xi", "m s", "integral of the position error p - p_d");
    e_p_ = log_.add<3>("e_p", "m", "position error p - p_d in N");
    e_R_ = log_.add<3>("e_R", "1", "attitude error 1/2 (R_d^T R - R^T R_d)^v");
    f_ = log_.add<1>("f", "N", "collective thrust along -b3");
  }
  std::string name() const override { return "skeleton"; }

  void initial_state(double, const Measurement&, std::span<double> x0) const override {
    std::fill(x0.begin(), x0.end(), 0.0);  // xi(0) = 0
  }

  ControllerStatus evaluate(double, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double> x, std::span<double> x_dot, ControlCommand& cmd,
                            ChannelValues* log) const override {
    cmd = ControlCommand{};
    std::fill(x_dot.begin(), x_dot.end(), 0.0);
    bool finite = y.p.allFinite() && y.v.allFinite() && y.R.allFinite() && y.omega.allFinite();
    for (const auto& d : ref.d) finite = finite && d.allFinite();
    if (!finite) {  // never throw; finite outputs, and the status says why
      if (log) log->set_all_zero();
      return ControllerStatus::kNonFiniteInput;
    }
    // Position loop (N is north-east-down, e3 = kN3 points down, thrust acts along -b3):
    // F = m (p_d'' - g e3 - k_p e_p - k_v e_v - k_i xi), f = -F . b3.
    const Vec3 e_p = y.p - ref.d[0], e_v = y.v - ref.d[1];
    const Vec3 xi = get(x, xi_);
    const Vec3 F = m_.m * (ref.d[2] - m_.g * kN3 - p_.k_p * e_p - p_.k_v * e_v - p_.k_i * xi);
    cmd.thrust = -F.dot(y.R.col(2));
    // Attitude loop: b3_d = -F/|F|, heading north; tau = J (-k_R e_R - k_w omega) + omega x J
    // omega.
    const Vec3 b3d = -F.normalized();
    const Vec3 b2d = b3d.cross(Vec3::UnitX()).normalized();
    Mat3 R_d;
    R_d << b2d.cross(b3d), b2d, b3d;
    const Mat3 E = R_d.transpose() * y.R - y.R.transpose() * R_d;
    const Vec3 e_R = 0.5 * Vec3(E(2, 1), E(0, 2), E(1, 0));
    cmd.torque = m_.J.cwiseProduct(-p_.k_R * e_R - p_.k_w * y.omega) +
                 y.omega.cross(m_.J.cwiseProduct(y.omega));
    put(x_dot, xi_, e_p);  // xi' = e_p (the loop integrates or discretises it)
    if (log) {             // asked only when something records the log
      log->set(e_p_, e_p);
      log->set(e_R_, e_R);
      log->set(f_, cmd.thrust);
    }
    return ControllerStatus::kOk;
  }

 private:
  SkeletonParams p_;
  RigidBodyModel m_;
  ChannelId<3> xi_, e_p_, e_R_;
  ChannelId<1> f_;
};

}  // namespace dobibs
