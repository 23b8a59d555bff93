// The one table of controllers: config name -> display name, description, config section and
// factory. The config loader, the sweep's `controllers:` list, `--help` and the docs' key table
// read it; no other file lists controller names.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "dobibs/core/controller.hpp"

namespace dobibs {

struct ControllerEntry {
  const char* name;     ///< config spelling, e.g. "dob_ibs", "se3"
  const char* display;  ///< outputs and tables, e.g. "DOB-IBS"
  ControllerParams::Type type;
  const char* section;      ///< the law's own config section under controller ("" = top level)
  ControllerLaw (*law)();   ///< the law family's parameters with their defaults (its alternative)
  const char* description;  ///< one line for --help and docs
  std::unique_ptr<Controller> (*make)(const ControllerParams&, const VehicleParams& plant);
  bool error_system = false;  ///< obeys the paper's error system (checked by `verify`)
};

/// Every registered controller, in a stable order (the paper's four first).
std::span<const ControllerEntry> controller_registry();
/// The entry of a type (every enumerator is registered; asserts otherwise).
const ControllerEntry& controller_entry(ControllerParams::Type t);
/// The entries whose law is the alternative `law_index` of ControllerLaw (one law family).
std::vector<const ControllerEntry*> controllers_of_law(std::size_t law_index);
/// The entry spelled `name` in a config, or nullptr.
const ControllerEntry* find_controller(const std::string& name);

}  // namespace dobibs
