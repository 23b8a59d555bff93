// check-controller: the contract the built-in laws pass (tests/test_controller_contract.cpp),
// run on a plug-in: it loads, its declaration is sound, it is deterministic, its reset restarts
// it, its outputs are finite along the reference, it holds hover, it writes what it declares,
// it refuses non-finite inputs, two instances in two threads agree, and it flies. Each check
// runs in a child process, so that a plug-in that crashes fails its check with the signal
// instead of ending the report.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <thread>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/controller_registry.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/plugin/host.hpp"
#include "dobibs/sim/simulator.hpp"

namespace dobibs {

namespace {

/// Raised by a check: what failed and why.
struct CheckFailed {
  std::string why;
};

/// The inputs of one evaluation along the scenario's reference, perturbed deterministically
/// (a law sees errors, not only the reference).
struct Point {
  double t;
  Measurement y;
  ReferenceSample ref;
};

std::vector<Point> sequence(const Scenario& s, int n, double h, double scale) {
  const auto traj = make_trajectory(s.trajectory);
  std::vector<Point> out;
  for (int k = 0; k < n; ++k) {
    Point q;
    q.t = k * h;
    q.ref = traj->evaluate(q.t);
    const double a = 0.37 * k;
    q.y.p = q.ref.d[0] +
            scale * Vec3(0.2 * std::sin(a), 0.15 * std::cos(1.3 * a), 0.1 * std::sin(0.7 * a));
    q.y.v =
        q.ref.d[1] + scale * Vec3(0.3 * std::cos(a), -0.2 * std::sin(0.9 * a), 0.1 * std::cos(a));
    q.y.R = (Eigen::AngleAxisd(scale * 0.1 * std::sin(0.5 * a), Vec3::UnitZ()) *
             Eigen::AngleAxisd(scale * 0.08 * std::cos(0.8 * a), Vec3::UnitY()) *
             Eigen::AngleAxisd(scale * 0.06 * std::sin(1.1 * a), Vec3::UnitX()))
                .toRotationMatrix();
    q.y.omega = scale * Vec3(0.2 * std::sin(1.7 * a), -0.1 * std::cos(a), 0.05 * std::sin(a));
    out.push_back(q);
  }
  return out;
}

/// Every number one evaluation produced, for bitwise comparison.
std::vector<double> outputs(const ControlCommand& c, std::span<const double> xu,
                            const ChannelValues* log) {
  std::vector<double> v = {c.thrust, c.torque.x(), c.torque.y(), c.torque.z()};
  if (c.angular_acceleration)
    v.insert(v.end(), c.angular_acceleration->data(), c.angular_acceleration->data() + 3);
  v.insert(v.end(), xu.begin(), xu.end());
  if (log) v.insert(v.end(), log->values().begin(), log->values().end());
  return v;
}

/// Flies `law` along `pts` (state from initial_state, advanced by Euler or taken as the next
/// state); every evaluation's outputs in order. CheckFailed on a status other than kOk.
std::vector<std::vector<double>> fly(const Controller& law, const std::vector<Point>& pts,
                                     double h) {
  std::vector<double> x(static_cast<std::size_t>(law.state_size())), xu(x.size());
  ChannelValues log(law.log_layout());
  law.initial_state(pts.front().t, pts.front().y, x);
  std::vector<std::vector<double>> out;
  for (const Point& q : pts) {
    ControlCommand cmd;
    log.begin();
    const ControllerStatus st = law.evaluate(q.t, q.y, q.ref, x, xu, cmd, &log);
    if (st != ControllerStatus::kOk)
      throw CheckFailed{"at t = " + std::to_string(q.t) + " s: " + to_string(st) +
                        (st == ControllerStatus::kLawError ? ": " + law.error_message() : "")};
    out.push_back(outputs(cmd, xu, &log));
    if (law.state_update() == StateUpdate::kNextState)
      x = xu;
    else
      for (std::size_t i = 0; i < x.size(); ++i) x[i] += h * xu[i];
    law.project_state(x);
  }
  return out;
}

std::string first_difference(const std::vector<std::vector<double>>& a,
                             const std::vector<std::vector<double>>& b) {
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k)
    for (std::size_t i = 0; i < a[k].size() && i < b[k].size(); ++i)
      if (std::memcmp(&a[k][i], &b[k][i], sizeof(double)) != 0) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "evaluation %zu, output %zu: %.17g vs %.17g", k, i, a[k][i],
                      b[k][i]);
        return buf;
      }
  return a.size() == b.size() ? "" : "different numbers of evaluations";
}

struct Context {
  Scenario s;
  std::shared_ptr<const plugin::LoadedPlugin> lib;
  double h;
  std::unique_ptr<Controller> make() const { return make_controller(s.controller, s.vehicle); }
};

using ContractCheck = std::function<std::string(const Context&)>;

std::string schema_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string check_determinism(const Context& c) {
  const auto pts = sequence(c.s, 400, c.h, 1.0);
  const auto a = c.make(), b = c.make();
  const auto first = fly(*a, pts, c.h);
  if (const auto d = first_difference(first, fly(*a, pts, c.h)); !d.empty())
    throw CheckFailed{"the same instance gave other outputs for the same inputs (" + d + ")"};
  if (const auto d = first_difference(first, fly(*b, pts, c.h)); !d.empty())
    throw CheckFailed{"a second instance gave other outputs for the same inputs (" + d + ")"};
  return "400 evaluations bit-identical, twice on one instance and on a second one";
}

std::string check_reset(const Context& c) {
  const auto pts = sequence(c.s, 300, c.h, 1.0);
  const auto law = c.make();
  // Fly a different history first: a reset must forget it.
  fly(*law, sequence(c.s, 150, c.h, 3.0), c.h);
  const auto after = fly(*law, pts, c.h);
  const auto fresh = fly(*c.make(), pts, c.h);
  if (const auto d = first_difference(after, fresh); !d.empty())
    throw CheckFailed{"after another flight and a reset, the law differs from a fresh one (" + d +
                      "): the state it keeps outside its declared state survives reset"};
  return "a reset after another flight gives a fresh instance's outputs";
}

std::string check_reference(const Context& c) {
  const auto pts = sequence(c.s, static_cast<int>(std::min(c.s.duration, 60.0) / 0.05), 0.05, 0.0);
  const auto out = fly(*c.make(), pts, 0.05);
  for (std::size_t k = 0; k < out.size(); ++k)
    for (double v : out[k])
      if (!std::isfinite(v))
        throw CheckFailed{"a non-finite output at t = " + std::to_string(pts[k].t)};
  return std::to_string(out.size()) + " evaluations on the reference, every output finite";
}

std::string check_hover(const Context& c) {
  const auto law = c.make();
  const RigidBodyModel m = resolve_model(c.s.controller, c.s.vehicle);
  ReferenceSample ref;
  for (auto& d : ref.d) d = Vec3::Zero();
  ref.d[0] = Vec3(0.0, 0.0, -1.0);
  const Measurement y{ref.d[0], Vec3::Zero(), Mat3::Identity(), Vec3::Zero()};
  std::vector<double> x(static_cast<std::size_t>(law->state_size())), xu(x.size());
  law->initial_state(0.0, y, x);
  ControlCommand cmd;
  const ControllerStatus st = law->evaluate(0.0, y, ref, x, xu, cmd, nullptr);
  if (st != ControllerStatus::kOk)
    throw CheckFailed{std::string(to_string(st)) + ": " + law->error_message()};
  const double mg = m.m * m.g;
  char buf[240];
  if (std::abs(cmd.thrust - mg) > 1e-6 * mg) {
    std::snprintf(buf, sizeof buf,
                  "thrust %.9g N at hover on the reference, expected m g = %.9g N (within 1e-6 "
                  "relative)",
                  cmd.thrust, mg);
    throw CheckFailed{buf};
  }
  if (cmd.torque.lpNorm<Eigen::Infinity>() > 1e-6) {
    std::snprintf(buf, sizeof buf,
                  "torque (%.3g, %.3g, %.3g) N m at hover, expected 0 (within 1e-6)",
                  cmd.torque.x(), cmd.torque.y(), cmd.torque.z());
    throw CheckFailed{buf};
  }
  std::snprintf(buf, sizeof buf, "thrust %.9g N = m g, torque |tau| = %.2g N m", cmd.thrust,
                cmd.torque.norm());
  return buf;
}

std::string check_sizes(const Context& c) {
  // fly() asks for the log at every evaluation: the host refuses a value left unwritten or a
  // write beyond the declared sizes (plugin_controller.cpp).
  fly(*c.make(), sequence(c.s, 50, c.h, 1.0), c.h);
  return "state " + std::to_string(channel_values(c.lib->states())) + " and log " +
         std::to_string(channel_values(c.lib->logs())) +
         " values written exactly as declared at 50 evaluations";
}

std::string check_non_finite(const Context& c) {
  // The host never passes a non-finite number to a plug-in (the law's status is then
  // non-finite input); the plug-in is still asked directly, as a contract of its own.
  const dobibs_plugin& t = c.lib->table();
  const auto law = c.make();  // validates the parameters the raw instance gets
  std::vector<double> params;
  for (const auto& v : c.s.controller.plugin().params) params.push_back(v.value);
  const RigidBodyModel m = resolve_model(c.s.controller, c.s.vehicle);
  dobibs_setup setup{};
  setup.struct_size = sizeof setup;
  setup.params = params.data();
  setup.param_count = static_cast<int32_t>(params.size());
  setup.model = {m.m, {m.J.x(), m.J.y(), m.J.z()}, m.g};
  setup.sample_period = c.h;
  char err[plugin::kErrorSize] = {};
  void* inst = nullptr;
  if (t.create(&setup, &inst, err, sizeof err) != DOBIBS_OK)
    throw CheckFailed{std::string("create: ") + err};
  const int nx = channel_values(c.lib->states()), nl = channel_values(c.lib->logs());
  std::vector<double> x(static_cast<std::size_t>(nx), 0.0), xu(x.size()),
      log(static_cast<std::size_t>(nl));
  const char* fields[] = {"p", "v", "R", "omega", "ref", "x"};
  std::string problem;
  int refused = 0;
  for (const char* f : fields) {
    if (std::strcmp(f, "x") == 0 && nx == 0) continue;
    dobibs_input in{};
    in.struct_size = sizeof in;
    in.p[2] = -1.0;
    in.R[0] = in.R[4] = in.R[8] = 1.0;
    in.ref[0][2] = -1.0;
    in.x = x.data();
    in.x_size = nx;
    in.h = c.h;
    const double nan = std::nan("");
    if (!std::strcmp(f, "p")) in.p[0] = nan;
    if (!std::strcmp(f, "v")) in.v[1] = nan;
    if (!std::strcmp(f, "R")) in.R[4] = nan;
    if (!std::strcmp(f, "omega")) in.omega[2] = nan;
    if (!std::strcmp(f, "ref")) in.ref[0][0] = nan;
    if (!std::strcmp(f, "x")) x[0] = nan;
    dobibs_output out{};
    out.struct_size = sizeof out;
    out.x_update = xu.data();
    out.x_size = nx;
    out.log = log.data();
    out.log_size = nl;
    err[0] = '\0';
    const int rc = t.step(inst, &in, &out, err, sizeof err);
    x.assign(x.size(), 0.0);
    if (rc != DOBIBS_OK) {
      ++refused;
      continue;
    }
    bool finite = std::isfinite(out.thrust) && std::isfinite(out.torque[0]) &&
                  std::isfinite(out.torque[1]) && std::isfinite(out.torque[2]);
    for (double v : xu) finite = finite && std::isfinite(v);
    if (!finite && problem.empty())
      problem = std::string("a NaN in ") + f +
                " gave DOBIBS_OK with non-finite outputs: return DOBIBS_ERROR for inputs the law "
                "cannot use";
  }
  t.destroy(inst);
  if (!problem.empty()) throw CheckFailed{problem};
  return "NaN in each input refused (" + std::to_string(refused) +
         " with an error) or answered with finite outputs";
}

std::string check_threads(const Context& c) {
  const auto pts = sequence(c.s, 2000, c.h, 1.0);
  const auto serial = fly(*c.make(), pts, c.h);
  std::vector<std::vector<double>> a, b;
  std::string ea, eb;
  auto la = c.make(), lb = c.make();
  auto run = [&](const Controller& law, std::vector<std::vector<double>>& out, std::string& e) {
    try {
      out = fly(law, pts, c.h);
    } catch (const CheckFailed& f) {
      e = f.why;
    }
  };
  std::thread ta(run, std::cref(*la), std::ref(a), std::ref(ea));
  std::thread tb(run, std::cref(*lb), std::ref(b), std::ref(eb));
  ta.join();
  tb.join();
  if (!ea.empty() || !eb.empty()) throw CheckFailed{ea.empty() ? eb : ea};
  for (const auto* r : {&a, &b})
    if (const auto d = first_difference(serial, *r); !d.empty())
      throw CheckFailed{"two instances in two threads differ from one alone (" + d +
                        "): instances share mutable state"};
  return "two instances in two threads, 2000 evaluations each, bit-identical to one alone";
}

std::string check_flight(const Context& c) {
  const RunResult r = simulate(c.s, nullptr);
  char buf[320];
  std::snprintf(buf, sizeof buf, "%s, %.3g s (%s), RMSE %.4g m, max |p~| %.4g m",
                to_string(r.status), r.t_end, c.s.name.c_str(), r.metrics.rmse,
                r.metrics.max_error);
  if (!r.ok()) throw CheckFailed{std::string(buf) + ": " + r.reason};
  return buf;
}

/// Runs `check` in a child process; "" and its message, or why it failed.
bool run_isolated(const ContractCheck& check, const Context& c, std::string& message) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    ::close(fds[0]);
    std::string msg;
    char ok = 0;
    try {
      msg = check(c);
      ok = 1;
    } catch (const CheckFailed& f) {
      msg = f.why;
    } catch (const std::exception& e) {
      msg = std::string("threw: ") + e.what();
    }
    const std::string packet = std::string(1, ok) + msg;
    const char* p = packet.data();
    std::size_t left = packet.size();
    while (left > 0) {
      const ssize_t w = ::write(fds[1], p, left);
      if (w <= 0) break;
      p += w;
      left -= static_cast<std::size_t>(w);
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string packet;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) {
      packet.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status)) {
    message = std::string("the plug-in crashed: signal ") + std::to_string(WTERMSIG(status)) +
              " (" + strsignal(WTERMSIG(status)) + ")";
    return false;
  }
  if (packet.empty()) {
    message = "the check ended without a result (the plug-in exited the process?)";
    return false;
  }
  message = packet.substr(1);
  return packet[0] == 1;
}

}  // namespace

int cmd_check_controller(const CheckControllerOptions& o) {
  namespace fs = std::filesystem;
  std::vector<std::string> overrides = o.overrides;
  overrides.push_back("controller.type=plugin");
  // Given on the command line: relative to the working directory.
  overrides.push_back("controller.plugin.library=\"" +
                      fs::absolute(o.library).lexically_normal().string() + "\"");
  if (!o.params.empty()) overrides.push_back("controller.plugin.params=" + o.params);
  if (o.duration) {
    // The RMSE window: the second half of a shortened flight.
    overrides.push_back("duration=" + std::to_string(*o.duration));
    overrides.push_back("metrics.window_start=" + std::to_string(0.5 * *o.duration));
  }
  std::printf("check-controller %s\n", o.library.c_str());
  Context c;
  try {
    ConfigOptions co;
    co.config = o.config;
    co.overrides = overrides;
    c.s = load_from_options(co);
  } catch (const ConfigError& e) {
    std::printf("FAIL  load          %s\n", e.what());
    std::printf("result: FAIL (the library cannot be flown)\n");
    return 3;
  }
  c.lib = std::dynamic_pointer_cast<const plugin::LoadedPlugin>(c.s.controller.plugin().loaded);
  c.h = c.s.controller.mode == ControllerParams::Mode::kSampled ? 1.0 / c.s.controller.rate : 0.004;
  const dobibs_plugin& t = c.lib->table();
  std::string params;
  for (const auto& v : c.s.controller.plugin().params)
    params += (params.empty() ? "" : ", ") + v.name + " = " + schema_number(v.value);
  std::printf("PASS  load          '%s' (%s), ABI version %u, %s state update; parameters: %s\n",
              t.name, t.description ? t.description : "", t.abi_version,
              t.state_update == DOBIBS_STATE_NEXT ? "next-state" : "derivative",
              params.empty() ? "none" : params.c_str());
  std::string channels;
  for (const auto* list : {&c.lib->states(), &c.lib->logs()})
    for (const auto& ch : *list)
      channels +=
          (channels.empty() ? "" : ", ") + ch.name + "[" + std::to_string(ch.size) + "] " + ch.unit;
  std::printf("PASS  declaration   %d state and %d log values (%s)\n",
              channel_values(c.lib->states()), channel_values(c.lib->logs()),
              channels.empty() ? "none" : channels.c_str());
  const std::pair<const char*, ContractCheck> checks[] = {{"determinism", check_determinism},
                                                          {"reset", check_reset},
                                                          {"reference", check_reference},
                                                          {"hover", check_hover},
                                                          {"sizes", check_sizes},
                                                          {"non-finite", check_non_finite},
                                                          {"threads", check_threads},
                                                          {"flight", check_flight}};
  int failed = 0;
  for (const auto& [name, check] : checks) {
    std::string msg;
    const bool ok = run_isolated(check, c, msg);
    failed += ok ? 0 : 1;
    std::printf("%s  %-13s %s\n", ok ? "PASS" : "FAIL", name, msg.c_str());
    std::fflush(stdout);
  }
  if (failed) {
    std::printf("result: FAIL (%d of %zu checks)\n", failed, std::size(checks) + 2);
    return 3;
  }
  std::printf("result: PASS (%zu checks)\n", std::size(checks) + 2);
  return 0;
}

}  // namespace dobibs
