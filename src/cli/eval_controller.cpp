// `dobibs-sim eval-controller`: evaluate a controller at states read from a CSV file (or taken
// from a trace at given times) and write every intermediate, so a port of the law to a flight
// stack can be compared number by number. Works for every registered law through the
// Controller interface: its state names, declared log channels and constants.
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/io/trace_reader.hpp"

namespace dobibs {

namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) {
    const auto a = f.find_first_not_of(" \t\r");
    const auto b = f.find_last_not_of(" \t\r");
    out.push_back(a == std::string::npos ? "" : f.substr(a, b - a + 1));
  }
  return out;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// One output row: the status, and every other column as a number (t first).
struct OutRow {
  std::string status;
  std::vector<double> values;
};

/// eval-controller's own status: the law said ok but a value it returned is not finite.
constexpr const char* kNonFiniteOutput = "non-finite controller output";

/// Smallest accepted quaternion norm. A state written from a unit quaternion with any number of
/// significant digits has norm 1 to that precision; a norm below 1e-6 is no rotation (all-zero
/// rows, or garbage) and normalising it would amplify rounding by > 1e6 or pick the identity.
constexpr double kMinQuatNorm = 1e-6;

/// R_NB from the CSV's q_w..q_z (scalar first, normalised). Bad input: a norm below
/// kMinQuatNorm (zero, -0, tiny), naming the row. A non-finite component gives a NaN matrix,
/// which the law reports as non-finite input, as for any other column. The norm is taken after
/// scaling by the largest component, so 1e300-sized components are a rotation and nothing
/// overflows.
Mat3 rotation_from_csv_quat(std::array<double, 4> q, const std::string& where) {
  double big = 0.0;
  for (double c : q) {
    if (!std::isfinite(c)) return Mat3::Constant(std::numeric_limits<double>::quiet_NaN());
    big = std::max(big, std::abs(c));
  }
  double norm = 0.0;
  if (big > 0.0) {
    for (double& c : q) c /= big;
    norm = big * std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  }
  if (!(norm >= kMinQuatNorm))
    throw ConfigError(where +
                      ": columns q_w, q_x, q_y, q_z: the quaternion is not a rotation (norm " +
                      fmt(norm) + ", expected a unit quaternion, scalar first; norms below " +
                      fmt(kMinQuatNorm) + " are rejected)");
  return rotation_from_quat(q.data());
}

/// The input states as text fields: from the CSV file, or from a trace at the given times.
struct StateInput {
  std::string source;  ///< for messages: the CSV or the trace file
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> where;  ///< per row: "file:line" or "file at t = T s"
  std::string config_yaml;         ///< a trace's own scenario (empty for a CSV)
};

StateInput read_csv_states(const std::string& path) {
  StateInput in;
  in.source = path;
  std::ifstream f(path);
  if (!f) throw ConfigError(path + ": cannot be read");
  std::string line;
  if (!std::getline(f, line)) throw ConfigError(path + ": file is empty, expected a CSV header");
  in.header = split_csv(line);
  long lineno = 1;
  while (std::getline(f, line)) {
    check_interrupt("reading the states (eval-controller)");
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    in.rows.push_back(split_csv(line));
    in.where.push_back(path + ":" + std::to_string(lineno));
  }
  return in;
}

std::vector<double> parse_times(const std::string& text) {
  std::vector<double> out;
  for (const auto& f : split_csv(text)) {
    char* end = nullptr;
    const double v = std::strtod(f.c_str(), &end);
    if (f.empty() || *end != '\0' || !std::isfinite(v))
      throw ConfigError("--times: expected comma-separated times in seconds, e.g. 20,30.5; got '" +
                        f + "'");
    out.push_back(v);
  }
  if (out.empty()) throw ConfigError("--times: expected at least one time");
  return out;
}

StateInput read_trace_input(const std::string& path, const std::string& times) {
  const TraceStates ts = read_trace_states(path, parse_times(times));
  StateInput in;
  in.source = path;
  in.header = ts.columns;
  in.config_yaml = ts.config_yaml;
  for (const auto& r : ts.rows) {
    std::vector<std::string> f;
    for (double v : r) f.push_back(fmt(v));
    in.rows.push_back(std::move(f));
    in.where.push_back(path + " at t = " + fmt(r.front()) + " s");
  }
  return in;
}

/// The scenario for the law: -c FILE, else a trace's own, else the bundled one; then --set.
Scenario eval_scenario(const EvalOptions& o, const StateInput& in) {
  if (!o.config.empty() || in.config_yaml.empty()) return load_from_options(o);
  ConfigNode tree = parse_yaml(in.config_yaml, in.source + ": config_yaml");
  for (const auto& x : o.overrides) apply_override(tree, x);
  return scenario_from_tree(tree);
}

}  // namespace

std::string eval_controller_columns(const EvalOptions& o) {
  const Scenario s = load_from_options(o);
  const auto ctrl = make_controller(s.controller, s.vehicle);
  std::ostringstream out;
  const bool next = ctrl->state_update() == StateUpdate::kNextState;
  out << "Output columns of eval-controller for " << display_name(s.controller.type)
      << " (controller.type " << to_string(s.controller.type) << "), in order:\n"
      << "  t                 s     the input row's time\n"
      << "  status                  " << to_string(ControllerStatus::kOk) << ", "
      << to_string(ControllerStatus::kNonFiniteInput) << " or "
      << to_string(ControllerStatus::kGuardViolated) << "\n"
      << "  thrust            N     thrust command u, along -b3\n"
      << "  torque_x..z       N m   torque command tau in B, eq. (11)\n";
  for (const auto& n : ctrl->state_names())
    out << "  xdot_" << n << std::string(n.size() < 12 ? 12 - n.size() : 1, ' ') << "      "
        << (next ? "next value of the law's state " : "time derivative of the law's state ") << n
        << "\n";
  for (const auto& c : ctrl->log_channels()) {
    std::string cols = c.name;
    if (c.size == 3)
      cols += "_x.." + std::string("z");
    else if (c.size > 1)
      cols += "_0.." + std::to_string(c.size - 1);
    out << "  " << cols << std::string(cols.size() < 18 ? 18 - cols.size() : 1, ' ')
        << (c.unit.empty() ? std::string(6, ' ')
                           : c.unit + std::string(c.unit.size() < 6 ? 6 - c.unit.size() : 1, ' '))
        << c.description << "\n";
  }
  for (const auto& [name, value] : ctrl->constants())
    out << "  " << name << std::string(name.size() < 18 ? 18 - name.size() : 1, ' ')
        << "      a constant of the law's closed-loop error system at these gains, here "
        << fmt(value) << " (docs/controllers.md, docs/errata.md)\n";
  out << "Input columns: t, p_x..p_z, v_x..v_z, q_w..q_z (R_NB, scalar first), "
         "omega_x..omega_z, the law's state (";
  const auto names = ctrl->state_names();
  for (size_t i = 0; i < names.size(); ++i) out << (i ? ", " : "") << names[i];
  out << "), optionally pd{0..4}_{x,y,z} (the reference and its derivatives; default: the "
         "scenario's trajectory at t). See docs/controllers.md for the symbols.\n";
  return out.str();
}

int cmd_eval_controller(const EvalOptions& o) {
  if (o.columns) {
    std::fputs(eval_controller_columns(o).c_str(), stdout);
    return 0;
  }
  if (o.trace.empty() == o.input.empty())
    throw ConfigError(
        "eval-controller: give either a CSV of states or --trace FILE --times T1,T2,...");
  if (!o.trace.empty() && o.times.empty())
    throw ConfigError("--trace: give the times too (--times 20,30.5)");
  if (o.trace.empty() && !o.times.empty()) throw ConfigError("--times: needs --trace FILE");
  require_regular_file(o.trace.empty() ? o.input : o.trace);
  const StateInput input =
      o.trace.empty() ? read_csv_states(o.input) : read_trace_input(o.trace, o.times);
  const Scenario s = eval_scenario(o, input);
  const auto ctrl = make_controller(s.controller, s.vehicle);
  const auto traj = make_trajectory(s.trajectory);
  const auto& channels = ctrl->log_channels();
  const auto constants = ctrl->constants();

  if (!o.output.empty()) check_output_path(o.output);  // before any work, after every input
  const auto& header = input.header;
  const std::string source = input.source;
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  auto need = [&](const std::string& name) {
    if (!col.count(name))
      throw ConfigError(source + (o.trace.empty() ? ":1" : "") + ": missing column '" + name +
                        "'; expected t, p_x..p_z, v_x..v_z, q_w..q_z, omega_x..omega_z, the "
                        "controller state (" +
                        [&] {
                          std::string s2;
                          for (const auto& n : ctrl->state_names()) s2 += n + " ";
                          return s2;
                        }() +
                        ") and optionally pd{0..4}_{x,y,z}");
    return col[name];
  };
  const char* ax[3] = {"x", "y", "z"};
  std::vector<size_t> idx_state;
  for (const auto& n : ctrl->state_names()) idx_state.push_back(need(n));
  const size_t it = need("t");
  size_t ip[3], iv[3], iw[3], iq[4];
  for (int k = 0; k < 3; ++k) {
    ip[k] = need(std::string("p_") + ax[k]);
    iv[k] = need(std::string("v_") + ax[k]);
    iw[k] = need(std::string("omega_") + ax[k]);
  }
  const char* qn[4] = {"q_w", "q_x", "q_y", "q_z"};
  for (int k = 0; k < 4; ++k) iq[k] = need(qn[k]);
  bool have_ref = true;
  for (int d = 0; d <= 4; ++d)
    for (int k = 0; k < 3; ++k)
      have_ref = have_ref && col.count("pd" + std::to_string(d) + "_" + ax[k]);

  std::vector<std::string> names = {"t", "status", "thrust", "torque_x", "torque_y", "torque_z"};
  for (const auto& n : ctrl->state_names()) names.push_back("xdot_" + n);
  // The law's declared log channels, then its named constants.
  for (const auto& c : channel_columns(channels)) names.push_back(c);
  for (const auto& [name, value] : constants) names.push_back(name);

  std::vector<OutRow> rows;
  ChannelValues log(ctrl->log_layout());
  for (size_t row = 0; row < input.rows.size(); ++row) {
    check_interrupt("evaluating the controller (eval-controller)");
    const auto& f = input.rows[row];
    const std::string& where = input.where[row];
    auto num = [&](size_t i) {
      if (i >= f.size())
        throw ConfigError(where + ": expected " + std::to_string(header.size()) + " fields, got " +
                          std::to_string(f.size()));
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(f[i].c_str(), &end);
      if (f[i].empty() || *end != '\0')
        throw ConfigError(where + ": column '" + header[i] + "': expected a number, got '" + f[i] +
                          "'");
      // Overflow (e.g. 1e400) is not the number written: strtod returns +-HUGE_VAL. An explicit
      // inf or nan is taken as written (the law reports it as non-finite input); underflow to a
      // subnormal or zero is the nearest double and accepted.
      if (errno == ERANGE && std::isinf(v))
        throw ConfigError(where + ": column '" + header[i] + "': '" + f[i] +
                          "' is out of range of a double (|x| <= 1.7976931348623157e308)");
      return v;
    };
    const double t = num(it);
    Measurement m;
    for (int k = 0; k < 3; ++k) {
      m.p[k] = num(ip[k]);
      m.v[k] = num(iv[k]);
      m.omega[k] = num(iw[k]);
    }
    m.R = rotation_from_csv_quat({num(iq[0]), num(iq[1]), num(iq[2]), num(iq[3])}, where);
    ReferenceSample ref = traj->evaluate(t);
    if (have_ref)
      for (int d = 0; d <= 4; ++d)
        for (int k = 0; k < 3; ++k) ref.d[d][k] = num(col["pd" + std::to_string(d) + "_" + ax[k]]);
    std::vector<double> x, xdot(ctrl->state_size());
    for (size_t i : idx_state) x.push_back(num(i));
    ControlCommand cmd;
    log.begin();
    const auto st = ctrl->evaluate(t, m, ref, x, xdot, cmd, &log);
    if (!log.complete()) log_contract_violation(*ctrl, log);
    OutRow r;
    r.values = {t, cmd.thrust, cmd.torque[0], cmd.torque[1], cmd.torque[2]};
    r.values.insert(r.values.end(), xdot.begin(), xdot.end());
    r.values.insert(r.values.end(), log.values().begin(), log.values().end());
    for (const auto& [name, value] : constants) r.values.push_back(value);
    r.status = to_string(st);
    // Finite inputs can still overflow inside the law (p = 1e300 squares to inf): such a row is
    // not a valid evaluation, whatever the law's own status says.
    if (st == ControllerStatus::kOk &&
        !std::all_of(r.values.begin(), r.values.end(), [](double v) { return std::isfinite(v); }))
      r.status = kNonFiniteOutput;
    rows.push_back(std::move(r));
  }

  std::string format = o.format;
  if (format.empty())
    format =
        o.output.size() > 5 && o.output.substr(o.output.size() - 5) == ".json" ? "json" : "csv";
  if (format != "csv" && format != "json")
    throw ConfigError("--format: expected csv or json, got '" + format + "'");
  constexpr const char* kFormatting = "formatting the output (eval-controller)";
  std::ostringstream out;
  if (format == "csv") {
    for (size_t i = 0; i < names.size(); ++i) out << (i ? "," : "") << names[i];
    out << "\n";
    for (const auto& r : rows) {
      check_interrupt(kFormatting);
      out << fmt(r.values[0]) << "," << r.status;
      for (size_t i = 1; i < r.values.size(); ++i) out << "," << fmt(r.values[i]);
      out << "\n";
    }
  } else {
    out << "[\n";
    for (size_t n = 0; n < rows.size(); ++n) {
      check_interrupt(kFormatting);
      // JSON has no NaN or infinity: a non-finite value is null (its row's status says why).
      auto value = [](double v) { return std::isfinite(v) ? fmt(v) : std::string("null"); };
      const auto& r = rows[n];
      out << "  {\"" << names[0] << "\": " << value(r.values[0]) << ", \"" << names[1] << "\": \""
          << r.status << "\"";
      for (size_t i = 1; i < r.values.size(); ++i)
        out << ", \"" << names[i + 1] << "\": " << value(r.values[i]);
      out << "}" << (n + 1 < rows.size() ? "," : "") << "\n";
    }
    out << "]\n";
  }
  if (o.output.empty())
    std::fputs(out.str().c_str(), stdout);
  else
    write_file_atomic(o.output, out.str());
  return 0;
}

}  // namespace dobibs
