// The registry: each controller's name, display name, parameter family, description and
// factory, one line per law (ControllerParams::Type and ControllerLaw in core/scenario.hpp list
// the types and the families).
#include "dobibs/core/controller_registry.hpp"

#include <cassert>
#include <stdexcept>
#include <string>

#include "dobibs/core/controller_plugin.hpp"
#include "dobibs/core/controllers/px4_controller.hpp"
#include "dobibs/core/controllers/se3_controller.hpp"
#include "dobibs/core/dobibs_controller.hpp"

namespace dobibs {

namespace {

std::unique_ptr<Controller> make_backstepping(const ControllerParams& p, const VehicleParams& v) {
  return make_dobibs_controller(p, v);
}

// The plug-in's law from the library the loader opened (src/plugin/).
std::unique_ptr<Controller> make_plugin(const ControllerParams& p, const VehicleParams& v) {
  if (!p.plugin().loaded)
    throw std::logic_error(
        "make_controller: controller.type plugin without a loaded library (" +
        (p.plugin().library.empty() ? std::string("none named") : p.plugin().library) +
        "; scenarios from the config loader have it)");
  return p.plugin().loaded->make(p, v);
}

template <class P>
ControllerLaw law() {
  return P{};
}

using T = ControllerParams::Type;
const ControllerEntry kRegistry[] = {
    {"bs", "BS", T::kBS, "", &law<BacksteppingParams>, "backstepping (paper, Section 4)",
     &make_backstepping, true},
    {"dob_bs", "DOB-BS", T::kDobBS, "", &law<BacksteppingParams>,
     "backstepping with the disturbance observer (2)", &make_backstepping, true},
    {"ibs", "IBS", T::kIBS, "", &law<BacksteppingParams>, "integral backstepping",
     &make_backstepping, true},
    {"dob_ibs", "DOB-IBS", T::kDobIBS, "", &law<BacksteppingParams>,
     "disturbance observer-based integral backstepping (the paper's law)", &make_backstepping,
     true},
    {"se3", "SE3", T::kSE3, "se3", &law<Se3Params>,
     "geometric tracking on SE(3), Lee et al. 2010 (baseline, not in the paper)",
     &make_se3_controller},
    {"px4", "PX4", T::kPX4, "px4", &law<Px4Params>,
     "PX4-style multi-rate cascade, current defaults (baseline, not in the paper)",
     &make_px4_controller},
    {"plugin", "plugin", T::kPlugin, "plugin", &law<PluginParams>,
     "a law loaded from a shared library (controller.plugin.library; docs/plugins.md)",
     &make_plugin},
};

}  // namespace

std::span<const ControllerEntry> controller_registry() { return kRegistry; }

const ControllerEntry& controller_entry(ControllerParams::Type t) {
  for (const auto& e : kRegistry)
    if (e.type == t) return e;
  assert(false && "controller type not registered");
  return kRegistry[0];
}

std::vector<const ControllerEntry*> controllers_of_law(std::size_t law_index) {
  std::vector<const ControllerEntry*> out;
  for (const auto& e : kRegistry)
    if (e.law().index() == law_index) out.push_back(&e);
  return out;
}

void ControllerParams::select(Type t) {
  type = t;
  ControllerLaw fresh = controller_entry(t).law();
  if (fresh.index() != law.index()) law = std::move(fresh);
}

const ControllerEntry* find_controller(const std::string& name) {
  for (const auto& e : kRegistry)
    if (name == e.name) return &e;
  return nullptr;
}

std::unique_ptr<Controller> make_controller(const ControllerParams& p, const VehicleParams& plant) {
  const ControllerEntry& e = controller_entry(p.type);
  if (e.law().index() != p.law.index())
    throw std::logic_error(std::string("make_controller: controller.type ") + e.name +
                           " with another law family's parameters (use ControllerParams::select)");
  return e.make(p, plant);
}

const char* to_string(ControllerParams::Type t) { return controller_entry(t).name; }
const char* display_name(ControllerParams::Type t) { return controller_entry(t).display; }

const char* to_string(ControllerStatus s) {
  switch (s) {
    case ControllerStatus::kOk:
      return "ok";
    case ControllerStatus::kNonFiniteInput:
      return "non-finite controller input";
    case ControllerStatus::kGuardViolated:
      return "controller guard violated";
    case ControllerStatus::kLawError:
      return "controller error";
  }
  return "?";
}

RigidBodyModel resolve_model(const ControllerParams& p, const VehicleParams& plant) {
  RigidBodyModel model;
  model.m = p.model.mass.value_or(plant.mass);
  model.J = p.model.inertia.value_or(plant.inertia);
  model.g = p.model.gravity.value_or(plant.gravity);
  return model;
}

void log_contract_violation(const Controller& law, const ChannelValues& log) {
  throw std::logic_error("controller '" + law.name() + "' broke its log declaration: it " +
                         log.problem() + " (every evaluate() with a log writes each declared " +
                         "channel with its declared size; docs/adding-a-controller.md)");
}

}  // namespace dobibs
