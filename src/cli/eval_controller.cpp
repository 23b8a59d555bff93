// `dobibs-sim eval-controller`: evaluate a controller at states read from a CSV file (or taken
// from a trace at given times) and write every intermediate, so a port of the law to a flight
// stack can be compared number by number. Works for every registered law through the
// Controller interface: its state names, declared log channels and constants.
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/csv.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/io/input_file.hpp"
#include "dobibs/io/trace_reader.hpp"
#include "eval_states.hpp"

namespace dobibs {

namespace {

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

/// The scenario for the law: -c FILE, else a trace's own, else the bundled one; then --set.
Scenario eval_scenario(const EvalOptions& o, const StateSource& in) {
  if (!o.config.empty() || in.config_yaml().empty()) return load_from_options(o);
  ConfigNode tree = parse_yaml(in.config_yaml(), in.source() + ": config_yaml");
  apply_overrides(tree, o.overrides);
  return scenario_from_tree(tree);
}

/// The output, row by row: to stdout, or to a temporary file put in place at the end.
class OutputSink {
 public:
  explicit OutputSink(const std::string& path) {
    if (!path.empty()) file_ = std::make_unique<AtomicFile>(path);
  }
  void write(const std::string& text) {
    buf_ += text;
    if (buf_.size() >= (std::size_t{1} << 16)) flush();
  }
  void finish() {
    flush();
    if (file_) file_->commit(nullptr, 0);
  }

 private:
  void flush() {
    if (file_) {
      file_->append(buf_.data(), buf_.size());
    } else if (std::fwrite(buf_.data(), 1, buf_.size(), stdout) != buf_.size()) {
      throw OutputError("cannot write the output to stdout (" + std::string(std::strerror(errno)) +
                        ")");
    }
    buf_.clear();
  }
  std::unique_ptr<AtomicFile> file_;
  std::string buf_;
};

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
  std::string format = o.format;
  if (format.empty())
    format =
        o.output.size() > 5 && o.output.substr(o.output.size() - 5) == ".json" ? "json" : "csv";
  if (format != "csv" && format != "json")
    throw ConfigError("--format: expected csv or json, got '" + visible_text(format) + "'");
  // Every input through the safe reader: a regular file (a FIFO or device fails at once), noted
  // as an input so that -o cannot name it, a CSV within its size limit.
  if (!o.trace.empty()) require_regular_file(o.trace);
  StateSource input =
      o.trace.empty() ? StateSource(o.input) : StateSource(o.trace, parse_times(o.times));
  const Scenario s = eval_scenario(o, input);
  const auto ctrl = make_controller(s.controller, s.vehicle);
  const auto traj = make_trajectory(s.trajectory);
  const auto& channels = ctrl->log_channels();
  const auto constants = ctrl->constants();

  if (!o.output.empty()) check_output_path(o.output);  // before any work, after every input
  const auto& header = input.header();
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  std::vector<size_t> needed;
  auto need = [&](const std::string& name) {
    if (!col.count(name))
      throw ConfigError(input.header_where() + ": missing column '" + name +
                        "'; expected t, p_x..p_z, v_x..v_z, q_w..q_z, omega_x..omega_z, the "
                        "controller state (" +
                        [&] {
                          std::string s2;
                          for (const auto& n : ctrl->state_names()) s2 += n + " ";
                          return s2;
                        }() +
                        ") and optionally pd{0..4}_{x,y,z}");
    needed.push_back(col[name]);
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
  size_t iref[5][3] = {};
  if (have_ref)
    for (int d = 0; d <= 4; ++d)
      for (int k = 0; k < 3; ++k) iref[d][k] = need("pd" + std::to_string(d) + "_" + ax[k]);

  std::vector<std::string> names = {"t", "status", "thrust", "torque_x", "torque_y", "torque_z"};
  for (const auto& n : ctrl->state_names()) names.push_back("xdot_" + n);
  // The law's declared log channels, then its named constants.
  for (const auto& c : channel_columns(channels)) names.push_back(c);
  for (const auto& [name, value] : constants) names.push_back(name);

  // One input row as the law's arguments (bad input: a zero quaternion, naming the row).
  struct State {
    double t;
    Measurement m;
    ReferenceSample ref;
    std::vector<double> x;
  };
  auto state_of = [&](const std::vector<double>& f, const std::string& where) {
    State st;
    st.t = f[it];
    for (int k = 0; k < 3; ++k) {
      st.m.p[k] = f[ip[k]];
      st.m.v[k] = f[iv[k]];
      st.m.omega[k] = f[iw[k]];
    }
    st.m.R = rotation_from_csv_quat({f[iq[0]], f[iq[1]], f[iq[2]], f[iq[3]]}, where);
    st.ref = traj->evaluate(st.t);
    if (have_ref)
      for (int d = 0; d <= 4; ++d)
        for (int k = 0; k < 3; ++k) st.ref.d[d][k] = f[iref[d][k]];
    for (size_t i : idx_state) st.x.push_back(f[i]);
    return st;
  };
  // First pass over a CSV: every row is checked before anything is written.
  if (input.from_csv()) {
    input.for_each(needed, [&](const std::vector<double>& f, const std::string& where) {
      (void)state_of(f, where);
    });
    input.rewind();
  }

  constexpr const char* kEvaluating = "evaluating the controller (eval-controller)";
  OutputSink out(o.output);
  const bool json = format == "json";
  if (json) {
    out.write("[\n");
  } else {
    std::string line;
    for (size_t i = 0; i < names.size(); ++i) line += (i ? "," : "") + names[i];
    out.write(line + "\n");
  }
  std::string pending;  // JSON: the previous row, written once it is known not to be the last
  ChannelValues log(ctrl->log_layout());
  input.for_each(needed, [&](const std::vector<double>& f, const std::string& where) {
    check_interrupt(kEvaluating);
    State in = state_of(f, where);
    std::vector<double> xdot(ctrl->state_size());
    ControlCommand cmd;
    log.begin();
    const auto st = ctrl->evaluate(in.t, in.m, in.ref, in.x, xdot, cmd, &log);
    if (!log.complete()) log_contract_violation(*ctrl, log);
    OutRow r;
    r.values = {in.t, cmd.thrust, cmd.torque[0], cmd.torque[1], cmd.torque[2]};
    r.values.insert(r.values.end(), xdot.begin(), xdot.end());
    r.values.insert(r.values.end(), log.values().begin(), log.values().end());
    for (const auto& [name, value] : constants) r.values.push_back(value);
    r.status = to_string(st);
    // Finite inputs can still overflow inside the law (p = 1e300 squares to inf): such a row is
    // not a valid evaluation, whatever the law's own status says.
    if (st == ControllerStatus::kOk &&
        !std::all_of(r.values.begin(), r.values.end(), [](double v) { return std::isfinite(v); }))
      r.status = kNonFiniteOutput;
    std::string line;
    if (!json) {
      line = fmt(r.values[0]) + "," + r.status;
      for (size_t i = 1; i < r.values.size(); ++i) {
        line += ',';
        line += fmt(r.values[i]);
      }
      out.write(line + "\n");
      return;
    }
    // JSON has no NaN or infinity: a non-finite value is null (its row's status says why).
    auto value = [](double v) { return std::isfinite(v) ? fmt(v) : std::string("null"); };
    line = "  {\"" + names[0] + "\": " + value(r.values[0]) + ", \"" + names[1] + "\": \"" +
           r.status + "\"";
    for (size_t i = 1; i < r.values.size(); ++i)
      line += ", \"" + names[i + 1] + "\": " + value(r.values[i]);
    line += "}";
    if (!pending.empty()) out.write(pending + ",\n");
    pending = std::move(line);
  });
  if (json) out.write(pending.empty() ? "]\n" : pending + "\n]\n");
  input.check_unchanged();
  out.finish();
  return 0;
}

}  // namespace dobibs
