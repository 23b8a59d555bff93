// The built-in SE(3) law (src/core/controllers/se3_controller.cpp, compiled into this library)
// behind the plug-in ABI: everything it needs crosses the C table (measurement, the reference
// with its four derivatives, the model, the gains, its log), so flying it through the host's
// plug-in adapter must give the built-in law's bits (tests/test_plugin.cpp).
#include <array>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "dobibs/core/controllers/se3_controller.hpp"
#include "dobibs/plugin.h"

namespace dobibs {
// make_se3_controller (unused here) refers to it; the host's definition is not linked in.
RigidBodyModel resolve_model(const ControllerParams& p, const VehicleParams& plant) {
  return {p.model.mass.value_or(plant.mass), p.model.inertia.value_or(plant.inertia),
          p.model.gravity.value_or(plant.gravity)};
}
}  // namespace dobibs

namespace {

using namespace dobibs;

// The gains as scalars, per axis: k_x_x, k_x_y, k_x_z, k_v_x, ...
struct Schema {
  std::vector<std::string> names;
  std::vector<dobibs_param> params;
  std::vector<std::string> log_names, log_units, log_descriptions;
  std::vector<dobibs_channel> logs;
  dobibs_plugin table{};
};

const Schema& schema() {
  static const Schema* s = [] {
    auto* out = new Schema;
    const Se3Params d;
    const std::array<std::pair<const char*, Vec3>, 4> gains = {
        {{"k_x", d.k_x}, {"k_v", d.k_v}, {"k_R", d.k_R}, {"k_Omega", d.k_Omega}}};
    std::vector<double> defaults;
    for (const auto& [n, v] : gains)
      for (int i = 0; i < 3; ++i) {
        out->names.push_back(std::string(n) + "_" + "xyz"[i]);
        defaults.push_back(v[i]);
      }
    out->names.push_back("psi_d");
    defaults.push_back(d.psi_d);
    for (std::size_t i = 0; i < out->names.size(); ++i)
      out->params.push_back({nullptr, DOBIBS_PARAM_REAL, defaults[i],
                             i + 1 == out->names.size() ? -M_PI : 1e-9,
                             i + 1 == out->names.size() ? M_PI : 1e9, "SI", "Lee's gain"});
    for (std::size_t i = 0; i < out->names.size(); ++i) out->params[i].name = out->names[i].c_str();
    const Se3Controller proto(d, RigidBodyModel{}, VehicleParams{}.arm_length);
    for (const auto& c : proto.log_channels()) {
      out->log_names.push_back(c.name);
      out->log_units.push_back(c.unit);
      out->log_descriptions.push_back(c.description);
    }
    for (std::size_t i = 0; i < out->log_names.size(); ++i)
      out->logs.push_back({out->log_names[i].c_str(), proto.log_channels()[i].size,
                           out->log_units[i].c_str(), out->log_descriptions[i].c_str()});
    dobibs_plugin& t = out->table;
    t.abi_version = DOBIBS_PLUGIN_ABI_VERSION;
    t.struct_size = sizeof t;
    t.name = "SE3";
    t.description = "the built-in SE(3) law behind the plug-in ABI";
    t.state_update = DOBIBS_STATE_DERIVATIVE;
    t.params = out->params.data();
    t.param_count = static_cast<int32_t>(out->params.size());
    t.logs = out->logs.data();
    t.log_count = static_cast<int32_t>(out->logs.size());
    return out;
  }();
  return *s;
}

struct Instance {
  Se3Controller law;
  ChannelValues log;
  // The vehicle's arm length is not in the ABI's setup: the default vehicle's (the tests fly it).
  Instance(const Se3Params& p, const RigidBodyModel& m)
      : law(p, m, VehicleParams{}.arm_length), log(law.log_layout()) {}
};

int create(const dobibs_setup* s, void** instance, char* error, size_t size) {
  if (s->param_count != 13) {
    std::snprintf(error, size, "expected 13 parameters");
    return DOBIBS_ERROR;
  }
  Se3Params p;
  for (int i = 0; i < 3; ++i) {
    p.k_x[i] = s->params[i];
    p.k_v[i] = s->params[3 + i];
    p.k_R[i] = s->params[6 + i];
    p.k_Omega[i] = s->params[9 + i];
  }
  p.psi_d = s->params[12];
  const RigidBodyModel m{s->model.mass,
                         Vec3(s->model.inertia[0], s->model.inertia[1], s->model.inertia[2]),
                         s->model.gravity};
  *instance = new (std::nothrow) Instance(p, m);
  return *instance ? DOBIBS_OK : DOBIBS_ERROR;
}

int reset(void*, const dobibs_input*, double*, int32_t, char*, size_t) { return DOBIBS_OK; }

int step(void* instance, const dobibs_input* in, dobibs_output* out, char* error, size_t size) {
  auto& inst = *static_cast<Instance*>(instance);
  Measurement y;
  y.p = Vec3(in->p[0], in->p[1], in->p[2]);
  y.v = Vec3(in->v[0], in->v[1], in->v[2]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) y.R(i, j) = in->R[3 * i + j];
  y.omega = Vec3(in->omega[0], in->omega[1], in->omega[2]);
  ReferenceSample ref;
  for (int k = 0; k < 5; ++k) ref.d[k] = Vec3(in->ref[k][0], in->ref[k][1], in->ref[k][2]);
  ControlCommand cmd;
  ChannelValues* log = out->log ? &inst.log : nullptr;
  if (log) log->begin();
  const auto st = inst.law.evaluate(in->t, y, ref, {}, {}, cmd, log);
  if (st != ControllerStatus::kOk) {
    std::snprintf(error, size, "SE(3): %s", to_string(st));
    return DOBIBS_ERROR;
  }
  out->thrust = cmd.thrust;
  for (int i = 0; i < 3; ++i) out->torque[i] = cmd.torque[i];
  if (cmd.angular_acceleration) {
    out->has_angular_acceleration = 1;
    for (int i = 0; i < 3; ++i) out->angular_acceleration[i] = (*cmd.angular_acceleration)[i];
  }
  if (log) std::memcpy(out->log, log->values().data(), sizeof(double) * log->values().size());
  return DOBIBS_OK;
}

void destroy(void* instance) { delete static_cast<Instance*>(instance); }

}  // namespace

namespace dobibs {
const char* to_string(ControllerStatus s) {
  return s == ControllerStatus::kNonFiniteInput ? "non-finite input" : "error";
}
}  // namespace dobibs

extern "C" DOBIBS_PLUGIN_EXPORT const dobibs_plugin* dobibs_plugin_entry(uint32_t version) {
  if (version != DOBIBS_PLUGIN_ABI_VERSION) return nullptr;
  static const dobibs_plugin* table = [] {
    auto* t = new dobibs_plugin(schema().table);
    t->create = &create;
    t->reset = &reset;
    t->step = &step;
    t->destroy = &destroy;
    return t;
  }();
  return table;
}
