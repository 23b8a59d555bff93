// `dobibs-sim eval-controller`: evaluate a controller at states read from a CSV file and write
// every intermediate, so a port of the law to a flight stack can be compared number by number.
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/h5_trace.hpp"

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

}  // namespace

int cmd_eval_controller(const EvalOptions& o) {
  const Scenario s = load_from_options(o);
  const auto ctrl = make_controller(s.controller, s.vehicle);
  const auto traj = make_trajectory(s.trajectory);
  const auto channels = ctrl->log_channels();
  const auto constants = ctrl->constants();

  std::ifstream in(o.input);
  if (!in) throw ConfigError(o.input + ": cannot be read");
  std::string line;
  if (!std::getline(in, line)) throw ConfigError(o.input + ": file is empty, expected a CSV header");
  const auto header = split_csv(line);
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  auto need = [&](const std::string& name) {
    if (!col.count(name))
      throw ConfigError(o.input + ":1: missing column '" + name +
                        "'; expected t, p_x..p_z, v_x..v_z, q_w..q_z, omega_x..omega_z, the "
                        "controller state (" + [&] {
                          std::string s2;
                          for (const auto& n : ctrl->state_names()) s2 += n + " ";
                          return s2;
                        }() + ") and optionally pd{0..4}_{x,y,z}");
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
    for (int k = 0; k < 3; ++k) have_ref = have_ref && col.count("pd" + std::to_string(d) + "_" + ax[k]);

  std::vector<std::string> names = {"t", "status", "thrust", "torque_x", "torque_y", "torque_z"};
  for (const auto& n : ctrl->state_names()) names.push_back("xdot_" + n);
  // The law's declared log channels, then its named constants.
  for (const auto& c : log_columns(channels)) names.push_back(c);
  for (const auto& [name, value] : constants) names.push_back(name);

  std::vector<std::vector<std::string>> rows;
  long lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto f = split_csv(line);
    auto num = [&](size_t i) {
      if (i >= f.size())
        throw ConfigError(o.input + ":" + std::to_string(lineno) + ": expected " +
                          std::to_string(header.size()) + " fields, got " + std::to_string(f.size()));
      char* end = nullptr;
      const double v = std::strtod(f[i].c_str(), &end);
      if (f[i].empty() || *end != '\0')
        throw ConfigError(o.input + ":" + std::to_string(lineno) + ": column '" + header[i] +
                          "': expected a number, got '" + f[i] + "'");
      return v;
    };
    const double t = num(it);
    Measurement m;
    for (int k = 0; k < 3; ++k) {
      m.p[k] = num(ip[k]);
      m.v[k] = num(iv[k]);
      m.omega[k] = num(iw[k]);
    }
    const double q[4] = {num(iq[0]), num(iq[1]), num(iq[2]), num(iq[3])};
    m.R = rotation_from_quat(q);
    ReferenceSample ref = traj->evaluate(t);
    if (have_ref)
      for (int d = 0; d <= 4; ++d)
        for (int k = 0; k < 3; ++k) ref.d[d][k] = num(col["pd" + std::to_string(d) + "_" + ax[k]]);
    std::vector<double> x, xdot(ctrl->state_size());
    for (size_t i : idx_state) x.push_back(num(i));
    ControlCommand cmd;
    ControllerLog log;
    const auto st = ctrl->evaluate(t, m, ref, x, xdot, cmd, &log);
    std::vector<std::string> r = {fmt(t), to_string(st), fmt(cmd.thrust)};
    for (int k = 0; k < 3; ++k) r.push_back(fmt(cmd.torque[k]));
    for (double v : xdot) r.push_back(fmt(v));
    log.resize(static_cast<size_t>(log_size(channels)), 0.0);  // a non-ok status may leave it empty
    for (double v : log) r.push_back(fmt(v));
    for (const auto& [name, value] : constants) r.push_back(fmt(value));
    rows.push_back(std::move(r));
  }

  std::string format = o.format;
  if (format.empty())
    format = o.output.size() > 5 && o.output.substr(o.output.size() - 5) == ".json" ? "json" : "csv";
  if (format != "csv" && format != "json")
    throw ConfigError("--format: expected csv or json, got '" + format + "'");
  std::ostringstream out;
  if (format == "csv") {
    for (size_t i = 0; i < names.size(); ++i) out << (i ? "," : "") << names[i];
    out << "\n";
    for (const auto& r : rows) {
      for (size_t i = 0; i < r.size(); ++i) out << (i ? "," : "") << r[i];
      out << "\n";
    }
  } else {
    out << "[\n";
    for (size_t n = 0; n < rows.size(); ++n) {
      out << "  {";
      for (size_t i = 0; i < names.size(); ++i) {
        const bool str = names[i] == "status";
        const std::string v = rows[n][i] == "nan" ? "null" : rows[n][i];
        out << (i ? ", " : "") << "\"" << names[i] << "\": " << (str ? "\"" + v + "\"" : v);
      }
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
