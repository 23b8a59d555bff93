// The host side of the controller plug-in ABI (include/dobibs/plugin.h): loading a library,
// checking its table, and the law that flies it (a Controller over the table's functions).
// Only this layer includes <dlfcn.h>.
#pragma once

#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "dobibs/core/channels.hpp"
#include "dobibs/core/controller_plugin.hpp"
#include "dobibs/plugin.h"

namespace dobibs::plugin {

/// A library that cannot be flown: missing, not a plug-in, another ABI version, a malformed
/// table, or parameters it refuses. what() names the file and says what to do.
class PluginError : public std::runtime_error {
 public:
  explicit PluginError(const std::string& what) : std::runtime_error(what) {}
};

/// One declared parameter, checked at load (name, kind, range, default within range).
struct ParamSpec {
  std::string name;
  PluginParamValue::Kind kind = PluginParamValue::Kind::kReal;
  double default_value = 0.0, min = 0.0, max = 0.0;
  std::string unit, description;
};

/// A loaded, checked plug-in. Immutable; shared by every scenario and run that names the file.
class LoadedPlugin final : public ControllerPlugin,
                           public std::enable_shared_from_this<LoadedPlugin> {
 public:
  LoadedPlugin(std::string path, void* handle, const dobibs_plugin* table,
               std::uint64_t content_digest = 0);

  std::string name() const override { return table_->name; }
  std::uint64_t content_digest() const override { return content_digest_; }
  std::unique_ptr<Controller> make(const ControllerParams& params,
                                   const VehicleParams& plant) const override;

  /// The file as given to load() (resolved by the caller).
  const std::string& path() const { return path_; }
  const dobibs_plugin& table() const { return *table_; }
  const std::vector<ParamSpec>& params() const { return params_; }
  const std::vector<Channel>& states() const { return states_; }
  const std::vector<Channel>& logs() const { return logs_; }
  /// The parameters with their defaults (what a scenario that sets none flies).
  std::vector<PluginParamValue> default_values() const;

 private:
  std::string path_;
  void* handle_;
  const dobibs_plugin* table_;
  std::vector<ParamSpec> params_;
  std::vector<Channel> states_, logs_;
  std::uint64_t content_digest_ = 0;
};

/// Loads the plug-in at `path` (dlopen with RTLD_NOW | RTLD_LOCAL), checks its table and
/// returns it; a file loaded before (same canonical path) is returned again. Libraries stay
/// loaded until the process exits (a plug-in's static data may outlive its instances).
/// PluginError for every way the file can fail to be a plug-in of this ABI version.
std::shared_ptr<const LoadedPlugin> load(const std::string& path);

/// The ABI's input of one evaluation: the measurement (R_NB row-major), the reference (null:
/// zeros, at reset), the law's state x (empty: NULL) and the sample period h [s].
dobibs_input abi_input(double t, const Measurement& y, const ReferenceSample* ref,
                       std::span<const double> x, double h);

/// The size of the error buffer passed to every plug-in function.
inline constexpr std::size_t kErrorSize = 512;

}  // namespace dobibs::plugin
