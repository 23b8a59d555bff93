#include "dobibs/sim/verify.hpp"

#include <cstdio>
#include <optional>
#include <sstream>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/controller_registry.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/io/json.hpp"

namespace dobibs {

namespace {

/// Theorem 1 is about the backstepping laws' error system: verify checks the four of them, with
/// the configured law's gains. Another law (a baseline such as se3 or px4) has no such system,
/// and checking the backstepping laws instead would answer another question.
[[noreturn]] void refuse_law(const std::string& name, const std::string& where) {
  std::string laws;
  for (const ControllerEntry& e : controller_registry())
    if (e.error_system) laws += std::string(laws.empty() ? "" : ", ") + e.name;
  throw ConfigError(where +
                    "controller.type: verify checks Theorem 1, the closed-loop error "
                    "system of the backstepping laws (" +
                    laws + "), with the configured law's gains; controller.type " + name +
                    " has no such error system (use run or eval-controller for it)");
}

}  // namespace

Scenario verify_setting(const Scenario* loaded, const std::vector<std::string>& overrides,
                        std::optional<double> duration, const std::string& where) {
  Scenario s;
  if (!loaded) {
    s = with_overrides(verification_scenario(), overrides);
  } else {
    // The theorem's setting, whatever the file says: continuous control, ideal actuators, exact
    // sensors, no wind, a constant d_f (the file's, or the default one).
    s = *loaded;
    const Scenario v = verification_scenario();
    s.controller.mode = v.controller.mode;
    s.actuator.model = v.actuator.model;
    s.sensors = v.sensors;
    s.wind = v.wind;
    if (!std::holds_alternative<ConstantForce>(s.disturbance.model)) s.disturbance = v.disturbance;
    s.limits.ground_z.reset();
  }
  if (!controller_entry(s.controller.type).error_system)
    refuse_law(controller_entry(s.controller.type).name, where);
  if (duration) {
    if (!(*duration > 0.0) || *duration > 1e4)
      throw ConfigError("--duration: expected a number of seconds in (0, 1e4]");
    s.duration = *duration;
  }
  s.metrics.window_start = 0.0;
  s.metrics.window_end.reset();
  check_scenario(s);  // the theorem's setting is built in code: validate it like a file
  return s;
}

bool verify_passed(const std::vector<VerifyReport>& reports) {
  bool pass = true;
  for (const auto& r : reports)
    pass = pass && r.status == "ok" && r.max_rel_residual < 1e-6 && r.V5_nonincreasing &&
           r.max_decay_error < 1e-6;
  return pass;
}

int cmd_verify(const VerifyOptions& o) {
  // A --set of the law is looked at first: the theorem's setting (continuous control) would
  // reject a discrete law with a message about the mode instead.
  for (const auto& x : o.overrides) {
    const auto eq = x.find('=');
    if (eq == std::string::npos || x.substr(0, eq) != "controller.type") continue;
    const ConfigNode v = parse_yaml(x.substr(eq + 1), "--set controller.type");
    if (v.kind != ConfigNode::Kind::kScalar) continue;
    if (const ControllerEntry* e = find_controller(v.scalar); e && !e->error_system)
      refuse_law(e->name, "--set ");
  }
  std::optional<Scenario> loaded;
  if (!o.config.empty()) loaded = load_scenario(o.config, o.overrides);
  const Scenario s = verify_setting(loaded ? &*loaded : nullptr, o.overrides, o.duration,
                                    o.config.empty() ? "" : o.config + ": ");
  if (!o.json.empty()) check_output_path(o.json);  // before the work, after every input
  const Vec3 d_f = std::get<ConstantForce>(s.disturbance.model).force;
  std::printf(
      "Closed-loop error system check (Theorem 1, errata): continuous control, ideal "
      "actuators, exact sensors,\nd_f = [%g, %g, %g] N, %g s, rtol %g, atol %g, %g samples/s.\n\n",
      d_f.x(), d_f.y(), d_f.z(), s.duration, s.integrator.rtol, s.integrator.atol, s.output.rate);
  const auto reports = verify_error_dynamics(s);
  const std::string table = format_verify_reports(reports);
  std::fputs(table.c_str(), stdout);
  const bool pass = verify_passed(reports);
  std::printf("\n%s\n", pass ? "PASS: the error states obey the corrected error system."
                             : "FAIL: see the table above.");
  if (!o.json.empty()) {
    // Through nlohmann-json (io/json.hpp): a NaN (e.g. no decay rate fitted on a short run)
    // is null, strings are escaped; valid JSON whatever the values.
    Json j = Json::array();
    for (const auto& r : reports)
      j.push_back({{"variant", r.variant},
                   {"status", r.status},
                   {"samples", r.samples},
                   {"max_rel_residual", r.max_rel_residual},
                   {"max_rel_residual_printed", r.max_rel_residual_printed},
                   {"max_abs_residual", r.max_abs_residual},
                   {"max_abs_residual_printed", r.max_abs_residual_printed},
                   {"k_df", r.k_df},
                   {"observed_decay_rate", r.observed_decay_rate},
                   {"max_decay_error", r.max_decay_error},
                   {"max_V5_dot_nominal", r.max_V5_dot_nominal},
                   {"max_rel_V5_identity", r.max_rel_V5_identity},
                   {"V5_nonincreasing", r.V5_nonincreasing}});
    write_json_file(o.json, j);
  }
  return pass ? 0 : 3;
}

}  // namespace dobibs
