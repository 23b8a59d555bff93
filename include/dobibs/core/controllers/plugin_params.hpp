// Parameters of a law loaded from a shared library (controller.type plugin, config section
// controller.plugin; the ABI is include/dobibs/plugin.h, the loader src/plugin/).
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace dobibs {

class ControllerPlugin;  // a loaded library's factory of laws (core/controller_plugin.hpp)

/// One parameter of the plug-in's schema with its value (the default unless the scenario set it).
struct PluginParamValue {
  enum class Kind { kReal, kInteger, kBoolean };
  std::string name;
  Kind kind = Kind::kReal;
  double value = 0.0;  ///< booleans are 0 or 1
};

struct PluginParams {
  static constexpr const char* kFamily = "a plug-in";  ///< its name in messages
  /// The shared library; a relative path in a config file is relative to that file, and the
  /// loader stores it resolved.
  std::string library;
  /// Every parameter the plug-in declares, in its schema's order (filled by the loader).
  std::vector<PluginParamValue> params;
  /// The loaded library (set by the loader; shared by every scenario that names the file).
  std::shared_ptr<const ControllerPlugin> loaded;
};

}  // namespace dobibs
