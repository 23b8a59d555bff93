// A header-only C++ layer over the controller plug-in ABI (dobibs/plugin.h, which stays the
// boundary: this header only fills its C table). A law is a class with its declarations as
// static members and three functions; DOBIBS_PLUGIN(Law) exports the entry point:
//
//   struct Pd {
//     static constexpr const char* name = "PD";
//     static constexpr const char* description = "cascaded PD";
//     static constexpr int32_t state_update = DOBIBS_STATE_DERIVATIVE;
//     static constexpr dobibs_param params[] = {{"k_p", DOBIBS_PARAM_REAL, 4, 0, 1e4, "1/s^2",
//                                                "position gain"}};
//     static constexpr dobibs_channel states[] = {{"xi", 3, "m s", "integral of e_p"}};
//     static constexpr dobibs_channel logs[] = {{"e_p", 3, "m", "position error"}};
//     explicit Pd(const dobibs::plugin::Setup& s) : k_p(s.param("k_p")) {}
//     void reset(const dobibs::plugin::Input& in, dobibs::plugin::Values x0);
//     void step(const dobibs::plugin::Input& in, dobibs::plugin::Output& out);
//     double k_p;
//   };
//   DOBIBS_PLUGIN(Pd)
//
// `states` and `logs` may be left out (no state, no log). Channels are addressed by name
// (in.state("xi"), out.log("e_p"), out.state_update("xi")), checked against the declaration;
// an exception thrown by the constructor, reset or step (a std::exception's what(), e.g.
// dobibs::plugin::Error) becomes the call's error message, so nothing but return codes crosses
// the boundary. Needs C++17. docs/plugins.md, "Writing it in C++".
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "dobibs/plugin.h"

namespace dobibs::plugin {

/// What a law throws to reject its parameters or an input (its message reaches the host).
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A run of doubles: a channel's values, the state, the initial state.
struct Values {
  double* data = nullptr;
  int32_t size = 0;
  double& operator[](int32_t i) const { return data[i]; }
  double* begin() const { return data; }
  double* end() const { return data + size; }
};
/// Read-only values (the measured state, a state channel).
struct ConstValues {
  const double* data = nullptr;
  int32_t size = 0;
  double operator[](int32_t i) const { return data[i]; }
  const double* begin() const { return data; }
  const double* end() const { return data + size; }
};

namespace detail {

/// The channels of a declaration list, by name: the offset of `name`'s values, -1 if absent.
inline int32_t offset_of(const dobibs_channel* channels, int32_t count, const char* name,
                         int32_t* size) {
  int32_t at = 0;
  for (int32_t i = 0; i < count; ++i) {
    if (std::strcmp(channels[i].name, name) == 0) {
      *size = channels[i].size;
      return at;
    }
    at += channels[i].size;
  }
  return -1;
}

/// The values of channel `name` in `base` (laid out as `channels`); Error if none is declared.
template <class T>
auto channel(T* base, const dobibs_channel* channels, int32_t count, const char* kind,
             const char* name) {
  int32_t size = 0;
  const int32_t at = offset_of(channels, count, name, &size);
  if (at < 0) throw Error(std::string("no ") + kind + " channel '" + name + "' is declared");
  using V = std::conditional_t<std::is_const_v<T>, ConstValues, Values>;
  return V{base ? base + at : nullptr, size};
}

template <class Law, class = void>
struct States {
  static constexpr const dobibs_channel* list = nullptr;
  static constexpr int32_t count = 0;
};
template <class Law>
struct States<Law, std::void_t<decltype(Law::states)>> {
  static constexpr const dobibs_channel* list = Law::states;
  static constexpr int32_t count =
      static_cast<int32_t>(sizeof(Law::states) / sizeof(Law::states[0]));
};
template <class Law, class = void>
struct Logs {
  static constexpr const dobibs_channel* list = nullptr;
  static constexpr int32_t count = 0;
};
template <class Law>
struct Logs<Law, std::void_t<decltype(Law::logs)>> {
  static constexpr const dobibs_channel* list = Law::logs;
  static constexpr int32_t count = static_cast<int32_t>(sizeof(Law::logs) / sizeof(Law::logs[0]));
};
template <class Law, class = void>
struct Params {
  static constexpr const dobibs_param* list = nullptr;
  static constexpr int32_t count = 0;
};
template <class Law>
struct Params<Law, std::void_t<decltype(Law::params)>> {
  static constexpr const dobibs_param* list = Law::params;
  static constexpr int32_t count =
      static_cast<int32_t>(sizeof(Law::params) / sizeof(Law::params[0]));
};

}  // namespace detail

/// What the constructor gets: the parameters (by name, defaults applied and ranges checked by
/// the host), the law's model and the sample period.
class Setup {
 public:
  Setup(const dobibs_setup& s, const dobibs_param* params, int32_t count)
      : s_(s), params_(params), count_(count) {}
  /// The value of parameter `name` (Error if the law declares none of that name).
  double param(const char* name) const {
    for (int32_t i = 0; i < count_ && i < s_.param_count; ++i)
      if (std::strcmp(params_[i].name, name) == 0) return s_.params[i];
    throw Error(std::string("no parameter '") + name + "' is declared");
  }
  double mass() const { return s_.model.mass; }                ///< m [kg]
  double inertia(int i) const { return s_.model.inertia[i]; }  ///< J_ii [kg m^2]
  double gravity() const { return s_.model.gravity; }          ///< g [m/s^2] along +z of N
  double sample_period() const { return s_.sample_period; }    ///< h [s]; 0 when continuous
  const dobibs_setup& raw() const { return s_; }

 private:
  const dobibs_setup& s_;
  const dobibs_param* params_;
  int32_t count_;
};

/// One evaluation's inputs (frames and units as dobibs_input): the measured state, the
/// reference's derivatives, the law's state by channel.
class Input {
 public:
  Input(const dobibs_input& in, const dobibs_channel* states, int32_t count)
      : in_(in), states_(states), count_(count) {}
  double t() const { return in_.t; }                         ///< time [s]
  ConstValues p() const { return {in_.p, 3}; }               ///< position in N [m]
  ConstValues v() const { return {in_.v, 3}; }               ///< velocity in N [m/s]
  double R(int i, int j) const { return in_.R[3 * i + j]; }  ///< R_NB
  ConstValues omega() const { return {in_.omega, 3}; }       ///< body rate in B [rad/s]
  /// d^k p_d / dt^k in N [m/s^k], k = 0..4.
  ConstValues ref(int k) const { return {in_.ref[k], 3}; }
  double h() const { return in_.h; }  ///< sample period [s] (0 when continuous)
  /// The values of state channel `name` (in reset(): nothing yet, Error).
  ConstValues state(const char* name) const {
    if (!in_.x) throw Error(std::string("state '") + name + "' read in reset()");
    return detail::channel(in_.x, states_, count_, "state", name);
  }
  const dobibs_input& raw() const { return in_; }

 private:
  const dobibs_input& in_;
  const dobibs_channel* states_;
  int32_t count_;
};

/// One evaluation's outputs: the command, the state update by channel, the log by channel.
class Output {
 public:
  Output(dobibs_output& out, const dobibs_channel* states, int32_t state_count,
         const dobibs_channel* logs, int32_t log_count)
      : out_(out), states_(states), state_count_(state_count), logs_(logs), log_count_(log_count) {}
  /// The collective u [N] along -b3 and the torques tau [N m] in B.
  void command(double thrust, double tau_x, double tau_y, double tau_z) {
    out_.thrust = thrust;
    out_.torque[0] = tau_x;
    out_.torque[1] = tau_y;
    out_.torque[2] = tau_z;
  }
  /// The angular acceleration omega_dot [rad/s^2] in B the law assigns (optional).
  void angular_acceleration(double wx, double wy, double wz) {
    out_.has_angular_acceleration = 1;
    out_.angular_acceleration[0] = wx;
    out_.angular_acceleration[1] = wy;
    out_.angular_acceleration[2] = wz;
  }
  /// Where state channel `name`'s x' (or x(t + h)) goes.
  Values state_update(const char* name) {
    return detail::channel(out_.x_update, states_, state_count_, "state", name);
  }
  /// Whether the host wants the log at this evaluation (it does not at every one).
  bool logging() const { return out_.log != nullptr; }
  /// Where log channel `name`'s values go; writes are dropped when the host wants no log.
  Values log(const char* name) {
    Values v = detail::channel(out_.log, logs_, log_count_, "log", name);
    if (!out_.log) {
      static thread_local double scratch[1024];
      v.data = scratch;
    }
    return v;
  }
  dobibs_output& raw() { return out_; }

 private:
  dobibs_output& out_;
  const dobibs_channel* states_;
  int32_t state_count_;
  const dobibs_channel* logs_;
  int32_t log_count_;
};

namespace detail {

inline int report(const char* what, char* error, std::size_t size) {
  if (error && size > 0) std::snprintf(error, size, "%s", what);
  return DOBIBS_ERROR;
}

/// Runs `f`, turning any exception into DOBIBS_ERROR with its message.
template <class F>
int guarded(F&& f, char* error, std::size_t size) noexcept {
  try {
    f();
    return DOBIBS_OK;
  } catch (const std::exception& e) {
    return report(e.what(), error, size);
  } catch (...) {
    return report("unknown exception", error, size);
  }
}

template <class Law>
struct Table {
  using S = States<Law>;
  using L = Logs<Law>;
  using P = Params<Law>;

  static int create(const dobibs_setup* s, void** instance, char* error, std::size_t size) {
    return guarded([&] { *instance = new Law(Setup(*s, P::list, P::count)); }, error, size);
  }
  static int reset(void* instance, const dobibs_input* in, double* x0, int32_t n, char* error,
                   std::size_t size) {
    return guarded(
        [&] {
          for (int32_t i = 0; i < n; ++i) x0[i] = 0.0;
          static_cast<Law*>(instance)->reset(Input(*in, S::list, S::count), Values{x0, n});
        },
        error, size);
  }
  static int step(void* instance, const dobibs_input* in, dobibs_output* out, char* error,
                  std::size_t size) {
    return guarded(
        [&] {
          Output o(*out, S::list, S::count, L::list, L::count);
          static_cast<Law*>(instance)->step(Input(*in, S::list, S::count), o);
        },
        error, size);
  }
  static void destroy(void* instance) { delete static_cast<Law*>(instance); }

  static const dobibs_plugin* get() {
    static const dobibs_plugin table = {DOBIBS_PLUGIN_ABI_VERSION,
                                        sizeof(dobibs_plugin),
                                        Law::name,
                                        Law::description,
                                        Law::state_update,
                                        P::list,
                                        P::count,
                                        S::list,
                                        S::count,
                                        L::list,
                                        L::count,
                                        &create,
                                        &reset,
                                        &step,
                                        &destroy};
    return &table;
  }
};

}  // namespace detail

/// The C table of `Law` (what DOBIBS_PLUGIN's entry point returns).
template <class Law>
const dobibs_plugin* table() {
  return detail::Table<Law>::get();
}

}  // namespace dobibs::plugin

/// Exports the entry point dobibs_plugin_entry for `Law` (once per shared library).
#define DOBIBS_PLUGIN(Law)                                                                      \
  extern "C" DOBIBS_PLUGIN_EXPORT const dobibs_plugin* dobibs_plugin_entry(uint32_t host_abi) { \
    return host_abi == DOBIBS_PLUGIN_ABI_VERSION ? ::dobibs::plugin::table<Law>() : nullptr;    \
  }
