// The cost of the plug-in boundary: the example PD law (examples/plugins/pd/pd.c) loaded as a
// plug-in (dlopen, the host's adapter with its checks) against the same source compiled into
// this binary and called directly by a built-in Controller, in interleaved rounds; the ratio
// of CPU times per round and their median. Two measures: the law's evaluate() alone on a
// fixed sequence of inputs, and whole runs of the paper scenario (without a trace).
//   dobibs_bench_plugin PLUGIN.so [rounds]
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/plugin.h"
#include "dobibs/plugin/host.hpp"
#include "dobibs/sim/simulator.hpp"

extern "C" const dobibs_plugin* pd_builtin_entry(uint32_t host_abi_version);

namespace {

using namespace dobibs;

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// The PD law built in: its C functions called directly, no loader, no checks.
class BuiltinPd final : public Controller {
 public:
  BuiltinPd(const ControllerParams& cp, const VehicleParams& plant) : t_(*pd_builtin_entry(1)) {
    for (int i = 0; i < t_.state_count; ++i)
      state_.add(t_.states[i].name, t_.states[i].size, t_.states[i].unit, "");
    for (int i = 0; i < t_.log_count; ++i)
      log_.add(t_.logs[i].name, t_.logs[i].size, t_.logs[i].unit, "");
    for (const auto& v : cp.plugin().params) params_.push_back(v.value);
    const RigidBodyModel m = resolve_model(cp, plant);
    h_ = cp.mode == ControllerParams::Mode::kSampled ? 1.0 / cp.rate : 0.0;
    dobibs_setup s{sizeof s,
                   params_.data(),
                   static_cast<int32_t>(params_.size()),
                   {m.m, {m.J.x(), m.J.y(), m.J.z()}, m.g},
                   h_};
    char err[256];
    t_.create(&s, &inst_, err, sizeof err);
    logbuf_.resize(static_cast<std::size_t>(log_.size()));
  }
  ~BuiltinPd() override { t_.destroy(inst_); }
  std::string name() const override { return "PD (built in)"; }
  void initial_state(double, const Measurement&, std::span<double> x0) const override {
    std::fill(x0.begin(), x0.end(), 0.0);
  }
  ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double> x, std::span<double> xu, ControlCommand& cmd,
                            ChannelValues* log) const override {
    const dobibs_input in = plugin::abi_input(t, y, &ref, x, h_);
    dobibs_output out{};
    out.x_update = xu.data();
    out.x_size = static_cast<int32_t>(xu.size());
    if (log) {
      out.log = logbuf_.data();
      out.log_size = static_cast<int32_t>(logbuf_.size());
    }
    char err[256];
    if (t_.step(inst_, &in, &out, err, sizeof err) != DOBIBS_OK) return ControllerStatus::kLawError;
    cmd.thrust = out.thrust;
    cmd.torque = Vec3(out.torque[0], out.torque[1], out.torque[2]);
    if (out.has_angular_acceleration)
      cmd.angular_acceleration = Vec3(out.angular_acceleration[0], out.angular_acceleration[1],
                                      out.angular_acceleration[2]);
    if (log)
      for (int c = 0; c < log_.count(); ++c) {
        const auto& ch = log_.channels()[static_cast<std::size_t>(c)];
        log->set(c, std::span<const double>(logbuf_.data() + ch.offset,
                                            static_cast<std::size_t>(ch.size)));
      }
    return ControllerStatus::kOk;
  }

 private:
  const dobibs_plugin& t_;
  std::vector<double> params_;
  double h_ = 0.0;
  void* inst_ = nullptr;
  mutable std::vector<double> logbuf_;
};

double evaluate_loop(const Controller& law, const Scenario& s, int n) {
  const auto traj = make_trajectory(s.trajectory);
  std::vector<double> x(static_cast<std::size_t>(law.state_size()), 0.0), xu(x.size());
  ControlCommand cmd;
  double sink = 0.0;
  const double t0 = cpu_seconds();
  for (int k = 0; k < n; ++k) {
    const double t = 0.004 * (k % 10000);
    const ReferenceSample ref = traj->evaluate(t);
    const Measurement y{ref.d[0] + Vec3(0.01, -0.02, 0.01), ref.d[1], Mat3::Identity(),
                        Vec3(0.01, 0.0, -0.01)};
    law.evaluate(t, y, ref, x, xu, cmd, nullptr);
    sink += cmd.thrust;
  }
  const double dt = cpu_seconds() - t0;
  if (!std::isfinite(sink)) std::printf("(non-finite)\n");
  return dt;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: dobibs_bench_plugin PLUGIN.so [rounds]\n");
    return 2;
  }
  const int rounds = argc > 2 ? std::max(1, std::atoi(argv[2])) : 9;
  const Scenario s = default_scenario(
      {"controller.type=plugin", std::string("controller.plugin.library=") + argv[1]});
  const auto plugin_law = make_controller(s.controller, s.vehicle);
  const BuiltinPd builtin_law(s.controller, s.vehicle);
  const ControllerFactory builtin = [](const ControllerParams& cp, const VehicleParams& v) {
    return std::unique_ptr<Controller>(new BuiltinPd(cp, v));
  };
  std::vector<double> eval_ratio, run_ratio, eval_ns, run_s;
  constexpr int kEvals = 2000000;
  for (int r = 0; r < rounds; ++r) {
    // Interleaved, alternating which goes first.
    double tp, tb, rp, rb;
    if (r % 2 == 0) {
      tp = evaluate_loop(*plugin_law, s, kEvals);
      tb = evaluate_loop(builtin_law, s, kEvals);
    } else {
      tb = evaluate_loop(builtin_law, s, kEvals);
      tp = evaluate_loop(*plugin_law, s, kEvals);
    }
    // Several runs per sample: one 60-s run takes ~40 ms, too short to time alone.
    constexpr int kRuns = 10;
    auto whole = [&](bool through_plugin) {
      const double t0 = cpu_seconds();
      for (int k = 0; k < kRuns; ++k) {
        const RunResult res =
            through_plugin ? simulate(s, nullptr) : simulate(s, nullptr, nullptr, builtin);
        if (!res.ok()) std::printf("run failed: %s\n", res.reason.c_str());
      }
      return (cpu_seconds() - t0) / kRuns;
    };
    if (r % 2 == 0) {
      rp = whole(true);
      rb = whole(false);
    } else {
      rb = whole(false);
      rp = whole(true);
    }
    eval_ratio.push_back(tp / tb);
    run_ratio.push_back(rp / rb);
    eval_ns.push_back(1e9 * tp / kEvals);
    run_s.push_back(rp);
    std::printf(
        "round %d: evaluate %.1f ns (plug-in) / %.1f ns (built in) = %.4f; "
        "60 s run %.3f s / %.3f s = %.4f\n",
        r, 1e9 * tp / kEvals, 1e9 * tb / kEvals, tp / tb, rp, rb, rp / rb);
  }
  std::printf(
      "median of %d interleaved rounds (CPU time, plug-in / built in): evaluate %.4f, "
      "whole run %.4f\n",
      rounds, median(eval_ratio), median(run_ratio));
  return 0;
}
