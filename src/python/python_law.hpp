// A control law written in Python (a subclass of dobibs.Controller) behind the C++ Controller
// interface, so that it flies in the sampled loop and in the SITL replica's pipeline exactly
// where a registered law would. The Python object owns its own state (reset() at switch-on,
// step() once per tick), so the law only runs where it is evaluated once per tick: sampled mode
// and the SITL pipeline, not continuous mode (whose right-hand side evaluates at trial states).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dobibs/core/controller.hpp"

namespace dobibs::python {

namespace py = pybind11;

/// What went wrong inside the Python law, shared by every instance a run builds: the first
/// exception's traceback (or a broken declaration), kept until the run returns.
struct LawError {
  std::string message;  ///< empty: no error
  /// One line for a record's reason: what raised, the exception and where (file:line).
  std::string summary;
  /// Called (under the GIL) when the error is recorded, e.g. to keep a sweep's first traceback.
  std::function<void(const LawError&)> on_error;
};

/// The log channels a dobibs.Controller subclass declares (its `log_channels` attribute: a
/// sequence of (name, size, unit, description)); ConfigError-like std::invalid_argument when the
/// declaration is malformed.
std::vector<Channel> declared_channels(const py::object& law);

/// The adapter: evaluate() acquires the GIL, fills the state and reference arrays handed to
/// step() in place (the same arrays every tick) and checks what step() returns. An exception in
/// Python (or a return value of the wrong shape, or a log channel left unwritten) is recorded in
/// `error` with its traceback and ends the run with a non-kOk status; nothing escapes into the
/// simulator.
class PythonLaw final : public Controller {
 public:
  /// `dt` is the period handed to step(): the tick period in sampled mode; in the SITL pipeline
  /// (`measured_dt`) the time since the previous call, `dt` at the first.
  PythonLaw(py::object law, const std::vector<Channel>& channels, double dt, bool measured_dt,
            std::shared_ptr<LawError> error);
  ~PythonLaw() override;

  std::string name() const override { return name_; }
  void initial_state(double t, const Measurement& y, std::span<double> x0) const override;
  ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double> x, std::span<double> x_update,
                            ControlCommand& cmd, ChannelValues* log) const override;
  StateUpdate state_update() const override { return StateUpdate::kNextState; }
  /// The recorded error's one-line summary (a run that ends on it has status controller_error).
  std::string error_message() const override { return error_->summary; }

 private:
  /// Records the pending Python exception (with its traceback) as the run's error.
  void record_python_error(const char* where) const;
  void record_error(const std::string& message, const std::string& summary = {}) const;

  py::object law_;
  std::string name_;
  double dt_;
  bool measured_dt_;
  std::shared_ptr<LawError> error_;
  // The arguments of step(), allocated once and refilled per tick.
  py::array_t<double> p_, v_, R_, omega_, pd_;
  py::object state_, reference_;
  py::object step_, reset_;
  py::list channel_names_;
  // The controller calls step() once per tick; the Python object is the law's state.
  mutable double t_prev_ = 0.0;
  mutable bool have_prev_ = false;
};

}  // namespace dobibs::python
