// The keys of controller.plugin: the library (loaded when read) and the parameters its own
// schema declares, read with the same strict checks as every other key (plugin_schema.cpp).
// Private to src/io.
#pragma once

#include "dobibs/core/scenario.hpp"
#include "schema.hpp"

namespace dobibs::schema {

/// Reads controller.plugin: `library` (relative to the file that names it), loads it, and
/// reads `params` against the plug-in's declared parameters (unknown key, type, range).
void read_plugin(Reader& r, PluginParams& p);
/// ConfigError at the controller section when controller.type plugin names no library.
void require_plugin_library(const Reader& controller, const PluginParams& p);

}  // namespace dobibs::schema
