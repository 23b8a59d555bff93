#include "plugin_schema.hpp"

#include <filesystem>

#include "dobibs/plugin/host.hpp"

namespace dobibs::schema {

namespace {
Check check_of(const plugin::ParamSpec& s) {
  if (std::isinf(s.min) && std::isinf(s.max)) return finite();
  return range(s.min, s.max);
}
}  // namespace

void read_plugin(Reader& r, PluginParams& p) {
  r("library", p.library);
  const ConfigNode* lib = r.node().find("library");
  // A relative path is relative to the config file that names it.
  if (lib && !p.library.empty() && !lib->file.empty() && lib->file[0] != '<' &&
      std::filesystem::path(p.library).is_relative())
    p.library =
        std::filesystem::absolute(std::filesystem::path(lib->file).parent_path() / p.library)
            .lexically_normal()
            .string();
  const ConfigNode* given = r.get("params");
  if (p.library.empty()) {
    if (lib) bad(*lib, r.key_path("library"), "the path of the plug-in's shared library");
    if (given)
      throw ConfigError(given->where() + ": " + r.key_path("params") +
                        ": the parameters of a plug-in need its library (" + r.key_path("library") +
                        ")");
    return;
  }
  std::shared_ptr<const plugin::LoadedPlugin> loaded;
  try {
    loaded = plugin::load(p.library);
  } catch (const plugin::PluginError& e) {
    throw ConfigError((lib ? lib->where() + ": " : std::string()) + r.key_path("library") + ": " +
                      e.what());
  }
  // A scenario read again (a merge, --set) keeps the values it held for the same library.
  std::vector<PluginParamValue> values = loaded->default_values();
  if (p.loaded == loaded)
    for (auto& v : values)
      for (const auto& old : p.params)
        if (old.name == v.name) v.value = old.value;
  if (given) {
    if (given->kind == ConfigNode::Kind::kNull) {
      // `params:` with nothing under it: the defaults.
    } else {
      Reader sub(*given, r.key_path("params"), r.locations());
      for (std::size_t i = 0; i < values.size(); ++i) {
        const plugin::ParamSpec& spec = loaded->params()[i];
        PluginParamValue& v = values[i];
        switch (spec.kind) {
          case PluginParamValue::Kind::kReal:
            sub(spec.name.c_str(), v.value, check_of(spec));
            break;
          case PluginParamValue::Kind::kInteger: {
            long n = static_cast<long>(v.value);
            sub(spec.name.c_str(), n, check_of(spec));
            v.value = static_cast<double>(n);
            break;
          }
          case PluginParamValue::Kind::kBoolean: {
            bool b = v.value != 0.0;
            sub(spec.name.c_str(), b);
            v.value = b ? 1.0 : 0.0;
            break;
          }
        }
      }
      sub.finish();
    }
  }
  p.params = std::move(values);
  p.loaded = std::move(loaded);
}

void require_plugin_library(const Reader& controller, const PluginParams& p) {
  if (!p.library.empty()) return;
  throw ConfigError(controller.node().where() + ": " + controller.key_path("plugin") +
                    ".library: expected the path of the plug-in's shared library for "
                    "controller.type plugin (docs/plugins.md)");
}

}  // namespace dobibs::schema
