// The law a plug-in flies: a Controller over the table's functions. It owns one instance of the
// plug-in (one per run), converts the host's types to the ABI's plain arrays and back, and
// checks what the plug-in hands back: its status, every number for finiteness, and that it
// wrote exactly the values its state and log declare (the buffers are filled with NaN before
// the call and end in guard values that must survive it).
#include <cmath>
#include <cstring>
#include <limits>

#include "dobibs/plugin/host.hpp"

namespace dobibs::plugin {

namespace {

constexpr int kGuard = 4;  // guard values after each buffer
constexpr double kGuardValue = -1.2345678901234567e300;

class PluginController final : public Controller {
 public:
  PluginController(std::shared_ptr<const LoadedPlugin> lib, const ControllerParams& cp,
                   const VehicleParams& plant)
      : lib_(std::move(lib)), t_(lib_->table()) {
    for (const auto& c : lib_->states()) state_.add(c.name, c.size, c.unit, c.description);
    for (const auto& c : lib_->logs()) log_.add(c.name, c.size, c.unit, c.description);
    const PluginParams& pp = cp.plugin();
    params_.reserve(lib_->params().size());
    for (const auto& spec : lib_->params()) {
      double v = spec.default_value;
      for (const auto& given : pp.params)
        if (given.name == spec.name) v = given.value;
      params_.push_back(v);
    }
    const RigidBodyModel m = resolve_model(cp, plant);
    h_ = cp.mode == ControllerParams::Mode::kSampled ? 1.0 / cp.rate : 0.0;
    dobibs_setup setup{};
    setup.struct_size = sizeof setup;
    setup.params = params_.data();
    setup.param_count = static_cast<int32_t>(params_.size());
    setup.model = {m.m, {m.J.x(), m.J.y(), m.J.z()}, m.g};
    setup.sample_period = h_;
    char err[kErrorSize] = {};
    void* inst = nullptr;
    if (t_.create(&setup, &inst, err, sizeof err) != DOBIBS_OK || !inst)
      throw PluginError(lib_->path() + ": the plug-in '" + name() + "' refused its parameters: " +
                        message(err, inst ? "create failed" : "create returned no instance"));
    instance_ = inst;
    x_buf_.assign(static_cast<std::size_t>(state_.size() + kGuard), 0.0);
    log_buf_.assign(static_cast<std::size_t>(log_.size() + kGuard), 0.0);
  }
  ~PluginController() override { t_.destroy(instance_); }
  PluginController(const PluginController&) = delete;
  PluginController& operator=(const PluginController&) = delete;

  std::string name() const override { return t_.name; }
  StateUpdate state_update() const override {
    return t_.state_update == DOBIBS_STATE_NEXT ? StateUpdate::kNextState
                                                : StateUpdate::kDerivative;
  }
  std::string error_message() const override { return error_; }

  void initial_state(double t, const Measurement& y, std::span<double> x0) const override {
    dobibs_input in = input(t, y, nullptr, {});
    char err[kErrorSize] = {};
    const int n = state_.size();
    prepare(x_buf_, n);
    const int rc = t_.reset(instance_, &in, x_buf_.data(), n, err, sizeof err);
    // A reset the host cannot use leaves x0 at zero; the first evaluation then reports why.
    reset_error_.clear();
    if (rc != DOBIBS_OK)
      reset_error_ = "reset returned an error: " + message(err, "no message");
    else if (const std::string bad = check_buffer(x_buf_, n, "state", state_); !bad.empty())
      reset_error_ = "reset " + bad;
    for (int i = 0; i < n; ++i)
      x0[static_cast<std::size_t>(i)] =
          reset_error_.empty() ? x_buf_[static_cast<std::size_t>(i)] : 0.0;
  }

  ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double> x, std::span<double> x_update,
                            ControlCommand& cmd, ChannelValues* log) const override {
    cmd = ControlCommand{};
    auto fail = [&](ControllerStatus st) {
      std::fill(x_update.begin(), x_update.end(), 0.0);
      if (log) log->set_all_zero();
      return st;
    };
    if (!finite_inputs(t, y, ref, x)) return fail(ControllerStatus::kNonFiniteInput);
    if (!reset_error_.empty()) {
      error_ = reset_error_;
      return fail(ControllerStatus::kLawError);
    }
    const dobibs_input in = input(t, y, &ref, x);
    dobibs_output out{};
    out.struct_size = sizeof out;
    out.thrust = std::numeric_limits<double>::quiet_NaN();
    for (double& v : out.torque) v = std::numeric_limits<double>::quiet_NaN();
    const int n = state_.size();
    prepare(x_buf_, n);
    out.x_update = x_buf_.data();
    out.x_size = n;
    if (log) {
      prepare(log_buf_, log_.size());
      out.log = log_buf_.data();
      out.log_size = log_.size();
    }
    // The message buffer is cleared only after a call wrote into it: clearing 512 bytes on
    // every step is a measurable share of a cheap law's cost.
    if (step_err_[0] != '\0') std::memset(step_err_, 0, sizeof step_err_);
    if (t_.step(instance_, &in, &out, step_err_, sizeof step_err_) != DOBIBS_OK) {
      error_ = "step returned an error at t = " + std::to_string(t) +
               " s: " + message(step_err_, "no message");
      std::memset(step_err_, 0, sizeof step_err_);
      return fail(ControllerStatus::kLawError);
    }
    std::string bad;
    if (!std::isfinite(out.thrust))
      bad = "returned a non-finite thrust";
    else if (!std::isfinite(out.torque[0]) || !std::isfinite(out.torque[1]) ||
             !std::isfinite(out.torque[2]))
      bad = "returned a non-finite torque";
    else if (out.has_angular_acceleration && !(std::isfinite(out.angular_acceleration[0]) &&
                                               std::isfinite(out.angular_acceleration[1]) &&
                                               std::isfinite(out.angular_acceleration[2])))
      bad = "returned a non-finite angular acceleration";
    else if (out.x_update != x_buf_.data() || out.x_size != n ||
             (log && (out.log != log_buf_.data() || out.log_size != log_.size())))
      bad = "changed the output buffers or their sizes (the host owns them)";
    else
      bad = check_buffer(x_buf_, n, "state update", state_);
    if (bad.empty() && log) bad = check_buffer(log_buf_, log_.size(), "log", log_);
    if (!bad.empty()) {
      error_ = "step at t = " + std::to_string(t) + " s " + bad;
      return fail(ControllerStatus::kLawError);
    }
    cmd.thrust = out.thrust;
    cmd.torque = Vec3(out.torque[0], out.torque[1], out.torque[2]);
    if (out.has_angular_acceleration)
      cmd.angular_acceleration = Vec3(out.angular_acceleration[0], out.angular_acceleration[1],
                                      out.angular_acceleration[2]);
    for (int i = 0; i < n; ++i)
      x_update[static_cast<std::size_t>(i)] = x_buf_[static_cast<std::size_t>(i)];
    if (log) {
      const auto& ch = log_.channels();
      for (std::size_t c = 0; c < ch.size(); ++c)
        log->set(static_cast<int>(c),
                 std::span<const double>(log_buf_.data() + ch[c].offset,
                                         static_cast<std::size_t>(ch[c].size)));
    }
    return ControllerStatus::kOk;
  }

 private:
  static std::string message(const char* err, const char* fallback) {
    const std::size_t n = strnlen(err, kErrorSize);
    return n == 0 ? std::string(fallback) : std::string(err, n);
  }
  /// NaN in the n values a call must write, guard values after them.
  static void prepare(std::vector<double>& buf, int n) {
    std::fill(buf.begin(), buf.begin() + n, std::numeric_limits<double>::quiet_NaN());
    std::fill(buf.begin() + n, buf.end(), kGuardValue);
  }
  /// "" when the n values are finite and the guard values intact; else what went wrong.
  static std::string check_buffer(const std::vector<double>& buf, int n, const char* what,
                                  const ChannelLayout& layout) {
    for (std::size_t i = static_cast<std::size_t>(n); i < buf.size(); ++i)
      if (std::memcmp(&buf[i], &kGuardValue, sizeof(double)) != 0)
        return std::string("wrote beyond its ") + what + " (" + std::to_string(n) +
               " values declared)";
    for (const auto& c : layout.channels())
      for (int k = 0; k < c.size; ++k)
        if (!std::isfinite(buf[static_cast<std::size_t>(c.offset + k)]))
          return std::string("left ") + what + " channel '" + c.name + "' value " +
                 std::to_string(k) + " of " + std::to_string(c.size) + " unwritten or not finite";
    return {};
  }
  static bool finite_inputs(double t, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double> x) {
    if (!std::isfinite(t) || !y.p.allFinite() || !y.v.allFinite() || !y.R.allFinite() ||
        !y.omega.allFinite())
      return false;
    for (const auto& d : ref.d)
      if (!d.allFinite()) return false;
    for (double v : x)
      if (!std::isfinite(v)) return false;
    return true;
  }
  dobibs_input input(double t, const Measurement& y, const ReferenceSample* ref,
                     std::span<const double> x) const {
    return abi_input(t, y, ref, x, h_);
  }

  std::shared_ptr<const LoadedPlugin> lib_;
  const dobibs_plugin& t_;
  std::vector<double> params_;
  double h_ = 0.0;
  void* instance_ = nullptr;
  // Scratch of this instance (one run, one thread): the buffers the plug-in writes and why it
  // last failed.
  mutable std::vector<double> x_buf_, log_buf_;
  mutable std::string error_, reset_error_;
  mutable char step_err_[kErrorSize] = {};
};

}  // namespace

dobibs_input abi_input(double t, const Measurement& y, const ReferenceSample* ref,
                       std::span<const double> x, double h) {
  dobibs_input in{};
  in.struct_size = sizeof in;
  in.t = t;
  for (int i = 0; i < 3; ++i) {
    in.p[i] = y.p[i];
    in.v[i] = y.v[i];
    in.omega[i] = y.omega[i];
    for (int j = 0; j < 3; ++j) in.R[3 * i + j] = y.R(i, j);
  }
  if (ref)
    for (int k = 0; k < 5; ++k)
      for (int i = 0; i < 3; ++i) in.ref[k][i] = ref->d[static_cast<std::size_t>(k)][i];
  in.x = x.empty() ? nullptr : x.data();
  in.x_size = static_cast<int32_t>(x.size());
  in.h = h;
  return in;
}

std::unique_ptr<Controller> LoadedPlugin::make(const ControllerParams& params,
                                               const VehicleParams& plant) const {
  return std::make_unique<PluginController>(shared_from_this(), params, plant);
}

}  // namespace dobibs::plugin
