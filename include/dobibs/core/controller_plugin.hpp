// What the core knows of a controller plug-in: a factory of laws behind an interface, so that
// the registry builds a plug-in's law without depending on how a library is loaded (dlopen
// lives in src/plugin/, the ABI in include/dobibs/plugin.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "dobibs/core/controller.hpp"

namespace dobibs {

class ControllerPlugin {
 public:
  virtual ~ControllerPlugin() = default;
  /// The law's name as the plug-in declares it (e.g. "PD").
  virtual std::string name() const = 0;
  /// A new instance of the law for one run (instances share no mutable state). Throws
  /// std::runtime_error with the plug-in's message when it refuses the parameters.
  virtual std::unique_ptr<Controller> make(const ControllerParams& params,
                                           const VehicleParams& plant) const = 0;
  /// A hash of the library's bytes as loaded: a configuration that names the library depends
  /// on its code, so a rebuilt library is another configuration (scenario_digest).
  virtual std::uint64_t content_digest() const { return 0; }
};

}  // namespace dobibs
