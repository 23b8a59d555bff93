#include "python_law.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace dobibs::python {

namespace {

/// A read-only view of one row of `a` (no copy): what the reference's named fields are.
py::array row_view(const py::array_t<double>& a, int row) {
  return py::array_t<double>({3}, {static_cast<py::ssize_t>(sizeof(double))}, a.data() + 3 * row,
                             a);
}

}  // namespace

std::vector<Channel> declared_channels(const py::object& law) {
  std::vector<Channel> out;
  if (!py::hasattr(law, "log_channels")) return out;
  const std::string cls = py::str(law.attr("__class__").attr("__name__"));
  ChannelLayout layout;  // checks names (non-empty, not repeated) as for a C++ law
  for (const py::handle item : law.attr("log_channels")) {
    const py::tuple t = py::tuple(py::reinterpret_borrow<py::object>(item));
    if (t.size() < 2 || t.size() > 4)
      throw std::invalid_argument(cls +
                                  ".log_channels: each entry is (name, size[, unit[, "
                                  "description]]), got " +
                                  std::string(py::repr(item)));
    const std::string name = py::str(t[0]);
    const int size = t[1].cast<int>();
    if (size < 1 || size > 1000)
      throw std::invalid_argument(cls + ".log_channels: channel '" + name +
                                  "': size must be in [1, 1000], got " + std::to_string(size));
    const std::string unit = t.size() > 2 ? std::string(py::str(t[2])) : "";
    const std::string desc = t.size() > 3 ? std::string(py::str(t[3])) : "";
    try {
      layout.add(name, size, unit, desc);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(cls + ".log_channels: " + e.what());
    }
  }
  return layout.channels();
}

PythonLaw::PythonLaw(py::object law, const std::vector<Channel>& channels, double dt,
                     bool measured_dt, std::shared_ptr<LawError> error)
    : law_(std::move(law)), dt_(dt), measured_dt_(measured_dt), error_(std::move(error)) {
  for (const Channel& c : channels) log_.add(c.name, c.size, c.unit, c.description);
  name_ = py::hasattr(law_, "name") && !law_.attr("name").is_none()
              ? std::string(py::str(law_.attr("name")))
              : std::string(py::str(law_.attr("__class__").attr("__name__")));
  p_ = py::array_t<double>(3);
  v_ = py::array_t<double>(3);
  R_ = py::array_t<double>({3, 3});
  omega_ = py::array_t<double>(3);
  pd_ = py::array_t<double>({5, 3});
  const py::module_ m = py::module_::import("dobibs.controller");
  state_ = m.attr("State")(p_, v_, R_, omega_);
  reference_ = m.attr("Reference")(pd_, row_view(pd_, 0), row_view(pd_, 1), row_view(pd_, 2),
                                   row_view(pd_, 3), row_view(pd_, 4));
  step_ = law_.attr("step");
  reset_ = law_.attr("reset");
  for (const Channel& c : channels) channel_names_.append(py::str(c.name));
}

PythonLaw::~PythonLaw() {
  // The Python objects are released here, under the GIL (the run may end with it released):
  // the members are left empty, so their own destructors touch nothing.
  py::gil_scoped_acquire gil;
  for (py::object* o :
       {static_cast<py::object*>(&channel_names_), &state_, &reference_, &step_, &reset_, &law_,
        static_cast<py::object*>(&p_), static_cast<py::object*>(&v_), static_cast<py::object*>(&R_),
        static_cast<py::object*>(&omega_), static_cast<py::object*>(&pd_)})
    o->release().dec_ref();
}

void PythonLaw::record_error(const std::string& message, const std::string& summary) const {
  if (!error_->message.empty()) return;
  error_->message = message;
  error_->summary = summary.empty() ? message.substr(0, message.find('\n')) : summary;
  if (error_->on_error) error_->on_error(*error_);
}

void PythonLaw::record_python_error(const char* where) const {
  py::error_already_set e;  // takes the pending exception
  std::string text, summary = std::string(where) + " raised ";
  try {
    const py::module_ tb = py::module_::import("traceback");
    const py::list lines = tb.attr("format_exception")(e.type(), e.value(), e.trace());
    for (const py::handle l : lines) text += py::str(l).cast<std::string>();
    const py::list only = tb.attr("format_exception_only")(e.type(), e.value());
    std::string last = only.empty() ? "" : py::str(only[only.size() - 1]).cast<std::string>();
    while (!last.empty() && (last.back() == '\n' || last.back() == ' ')) last.pop_back();
    summary += last.substr(0, 300);
    const py::list frames = tb.attr("extract_tb")(e.trace());
    if (!frames.empty()) {
      const py::object f = frames[frames.size() - 1];
      summary += " (" + py::str(f.attr("filename")).cast<std::string>() + ":" +
                 py::str(f.attr("lineno")).cast<std::string>() + ")";
    }
  } catch (const py::error_already_set&) {
    text = e.what();
    summary += text.substr(0, text.find('\n'));
  }
  record_error(name_ + "." + where + " raised:\n" + text, summary);
}

void PythonLaw::initial_state(double, const Measurement&, std::span<double>) const {
  py::gil_scoped_acquire gil;
  have_prev_ = false;
  if (!error_->message.empty()) return;
  try {
    reset_();
  } catch (py::error_already_set& e) {
    e.restore();
    record_python_error("reset()");
  }
}

ControllerStatus PythonLaw::evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                                     std::span<const double>, std::span<double>,
                                     ControlCommand& cmd, ChannelValues* log) const {
  py::gil_scoped_acquire gil;
  cmd = ControlCommand{};
  if (log) log->set_all_zero();
  if (!error_->message.empty()) return ControllerStatus::kLawError;
  // The arguments, refilled in place.
  double* p = const_cast<double*>(p_.data());
  double* v = const_cast<double*>(v_.data());
  double* R = const_cast<double*>(R_.data());
  double* w = const_cast<double*>(omega_.data());
  double* pd = const_cast<double*>(pd_.data());
  for (int k = 0; k < 3; ++k) {
    p[k] = y.p[k];
    v[k] = y.v[k];
    w[k] = y.omega[k];
    for (int j = 0; j < 3; ++j) R[3 * k + j] = y.R(k, j);  // row-major R_NB
    for (int d = 0; d < 5; ++d) pd[3 * d + k] = ref.d[static_cast<std::size_t>(d)][k];
  }
  const double dt = measured_dt_ && have_prev_ ? t - t_prev_ : dt_;
  t_prev_ = t;
  have_prev_ = true;
  try {
    const py::object out = step_(t, state_, reference_, dt);
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(out);
    if (!PySequence_Check(out.ptr()) || py::len(seq) != 2) {
      record_error(name_ + ".step() must return (collective, torques), got " +
                   std::string(py::repr(out)));
      return ControllerStatus::kLawError;
    }
    cmd.thrust = seq[0].cast<double>();
    const auto tau = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(seq[1]);
    if (!tau || tau.size() != 3) {
      if (!tau) PyErr_Clear();
      record_error(name_ + ".step(): torques must be 3 numbers [N m] in B, got " +
                   std::string(py::repr(seq[1])));
      return ControllerStatus::kLawError;
    }
    cmd.torque = Vec3(tau.data()[0], tau.data()[1], tau.data()[2]);
    if (log && log->layout().count() > 0) {
      const py::object d = law_.attr("log");
      for (int i = 0; i < log->layout().count(); ++i) {
        const Channel& c = log->layout().channels()[static_cast<std::size_t>(i)];
        const py::object key = channel_names_[static_cast<std::size_t>(i)];
        if (!PyMapping_HasKey(d.ptr(), key.ptr())) {
          record_error(name_ + ".step() did not write log channel '" + c.name +
                       "' (declared in log_channels; set self.log['" + c.name + "'])");
          return ControllerStatus::kLawError;
        }
        const auto a =
            py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(d[key]);
        if (!a || a.size() != c.size) {
          if (!a) PyErr_Clear();
          record_error(name_ + ": log channel '" + c.name + "' is declared with " +
                       std::to_string(c.size) + " value(s), step() wrote " +
                       std::string(py::repr(d[key])));
          return ControllerStatus::kLawError;
        }
        log->set(i, {a.data(), static_cast<std::size_t>(a.size())});
      }
    }
  } catch (py::error_already_set& e) {
    e.restore();
    record_python_error("step()");
    cmd = ControlCommand{};
    if (log) log->set_all_zero();
    return ControllerStatus::kLawError;
  } catch (const py::cast_error& e) {
    record_error(name_ + ".step(): collective must be a number [N], " + e.what());
    cmd = ControlCommand{};
    return ControllerStatus::kLawError;
  }
  return ControllerStatus::kOk;
}

}  // namespace dobibs::python
