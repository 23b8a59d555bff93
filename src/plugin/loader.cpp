// Loading a controller plug-in: the file, the entry point, the version, and every field of the
// table checked before the host calls anything (include/dobibs/plugin.h).
#include <dlfcn.h>
#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "dobibs/core/random.hpp"
#include "dobibs/plugin/host.hpp"

namespace dobibs::plugin {

namespace {

constexpr int kMaxChannelSize = 1024;
constexpr int kMaxCount = 4096;

bool is_identifier(const char* s) {
  if (!s || !*s) return false;
  if (!(std::isalpha(static_cast<unsigned char>(*s)) || *s == '_')) return false;
  for (const char* c = s; *c; ++c)
    if (!(std::isalnum(static_cast<unsigned char>(*c)) || *c == '_')) return false;
  return std::strlen(s) <= 64;
}

std::string text(const char* s) { return s ? s : ""; }

[[noreturn]] void malformed(const std::string& path, const std::string& what) {
  throw PluginError(path + ": malformed plug-in table: " + what +
                    " (include/dobibs/plugin.h says what each field holds)");
}

std::vector<Channel> checked_channels(const std::string& path, const char* list,
                                      const dobibs_channel* c, int32_t count) {
  if (count < 0 || count > kMaxCount)
    malformed(path, std::string(list) + "_count is " + std::to_string(count) + ", expected 0.." +
                        std::to_string(kMaxCount));
  if (count > 0 && !c) malformed(path, std::string(list) + " is NULL with a positive count");
  std::vector<Channel> out;
  std::set<std::string> names;
  int offset = 0;
  for (int32_t i = 0; i < count; ++i) {
    const std::string where = std::string(list) + "[" + std::to_string(i) + "]";
    if (!is_identifier(c[i].name))
      malformed(path, where + ".name '" + text(c[i].name) +
                          "' is not an identifier (letters, digits, '_', at most 64)");
    if (!names.insert(c[i].name).second)
      malformed(path, where + ".name '" + text(c[i].name) + "' is declared twice");
    if (c[i].size < 1 || c[i].size > kMaxChannelSize)
      malformed(path, where + " ('" + text(c[i].name) + "') declares " + std::to_string(c[i].size) +
                          " values, expected 1.." + std::to_string(kMaxChannelSize));
    if (!c[i].unit) malformed(path, where + ".unit is NULL (\"1\" for a dimensionless value)");
    out.push_back({c[i].name, c[i].size, c[i].unit, text(c[i].description), offset});
    offset += c[i].size;
  }
  return out;
}

std::vector<ParamSpec> checked_params(const std::string& path, const dobibs_plugin& t) {
  if (t.param_count < 0 || t.param_count > kMaxCount)
    malformed(path, "param_count is " + std::to_string(t.param_count));
  if (t.param_count > 0 && !t.params) malformed(path, "params is NULL with a positive count");
  std::vector<ParamSpec> out;
  std::set<std::string> names;
  for (int32_t i = 0; i < t.param_count; ++i) {
    const dobibs_param& p = t.params[i];
    const std::string where = "params[" + std::to_string(i) + "]";
    if (!is_identifier(p.name))
      malformed(path, where + ".name '" + text(p.name) + "' is not an identifier");
    if (!names.insert(p.name).second)
      malformed(path, where + ".name '" + text(p.name) + "' is declared twice");
    ParamSpec s;
    s.name = p.name;
    s.unit = text(p.unit);
    s.description = text(p.description);
    s.default_value = p.default_value;
    s.min = p.min;
    s.max = p.max;
    switch (p.kind) {
      case DOBIBS_PARAM_REAL:
        s.kind = PluginParamValue::Kind::kReal;
        break;
      case DOBIBS_PARAM_INTEGER:
        s.kind = PluginParamValue::Kind::kInteger;
        break;
      case DOBIBS_PARAM_BOOLEAN:
        s.kind = PluginParamValue::Kind::kBoolean;
        s.min = 0.0;
        s.max = 1.0;
        break;
      default:
        malformed(path, where + " ('" + s.name + "') has kind " + std::to_string(p.kind) +
                            ", expected DOBIBS_PARAM_REAL, _INTEGER or _BOOLEAN");
    }
    if (std::isnan(s.min) || std::isnan(s.max) || s.min > s.max)
      malformed(path, where + " ('" + s.name + "') has the range [" + std::to_string(s.min) + ", " +
                          std::to_string(s.max) + "]");
    const bool integral = s.kind != PluginParamValue::Kind::kReal;
    if (!std::isfinite(s.default_value) || s.default_value < s.min || s.default_value > s.max ||
        (integral && s.default_value != std::floor(s.default_value)) ||
        (s.kind == PluginParamValue::Kind::kBoolean && s.default_value != 0.0 &&
         s.default_value != 1.0))
      malformed(path, where + " ('" + s.name + "') has the default " +
                          std::to_string(s.default_value) + ", outside its own range");
    out.push_back(std::move(s));
  }
  return out;
}

struct Cache {
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<const LoadedPlugin>> loaded;
};
Cache& cache() {
  static Cache* c = new Cache;  // never destroyed: libraries stay loaded until exit
  return *c;
}

}  // namespace

LoadedPlugin::LoadedPlugin(std::string path, void* handle, const dobibs_plugin* table,
                           std::uint64_t content_digest)
    : path_(std::move(path)), handle_(handle), table_(table), content_digest_(content_digest) {
  const dobibs_plugin& t = *table_;
  if (!t.name || !*t.name) malformed(path_, "name is empty");
  if (t.state_update != DOBIBS_STATE_DERIVATIVE && t.state_update != DOBIBS_STATE_NEXT)
    malformed(path_, "state_update is " + std::to_string(t.state_update) +
                         ", expected DOBIBS_STATE_DERIVATIVE or DOBIBS_STATE_NEXT");
  for (auto [fn, what] : {std::pair{reinterpret_cast<const void*>(t.create), "create"},
                          {reinterpret_cast<const void*>(t.reset), "reset"},
                          {reinterpret_cast<const void*>(t.step), "step"},
                          {reinterpret_cast<const void*>(t.destroy), "destroy"}})
    if (!fn) malformed(path_, std::string("the function ") + what + " is NULL");
  params_ = checked_params(path_, t);
  states_ = checked_channels(path_, "states", t.states, t.state_count);
  logs_ = checked_channels(path_, "logs", t.logs, t.log_count);
}

std::vector<PluginParamValue> LoadedPlugin::default_values() const {
  std::vector<PluginParamValue> out;
  for (const auto& p : params_) out.push_back({p.name, p.kind, p.default_value});
  return out;
}

std::shared_ptr<const LoadedPlugin> load(const std::string& path) {
  namespace fs = std::filesystem;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int e = errno;
    if (e == ENOENT) throw PluginError(path + ": no such file (a plug-in's shared library)");
    throw PluginError(path + ": cannot be read (" + std::strerror(e) + ")");
  }
  if (!S_ISREG(st.st_mode))
    throw PluginError(path + ": not a regular file, expected a shared library (.so)");
  std::error_code ec;
  const std::string key = fs::weakly_canonical(fs::absolute(path), ec).string();
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  if (auto it = c.loaded.find(key); it != c.loaded.end()) return it->second;

  // The bytes about to be loaded, hashed: records of runs with this library name its code.
  std::uint64_t digest = 0;
  {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    if (!in.good() && !in.eof())
      throw PluginError(path + ": cannot be read (" + std::strerror(errno) + ")");
    digest = fnv1a(bytes.str());
  }
  // dlopen needs a slash to take the name as a path, not a library to search for.
  const std::string open_path = path.find('/') == std::string::npos ? "./" + path : path;
  void* handle = ::dlopen(open_path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = ::dlerror();
    throw PluginError(
        path + ": cannot be loaded as a shared library: " + (why ? why : "unknown dlopen error"));
  }
  ::dlerror();
  void* sym = ::dlsym(handle, DOBIBS_PLUGIN_ENTRY_SYMBOL);
  if (!sym) {
    ::dlclose(handle);
    throw PluginError(path + ": not a dobibs-sim plug-in: it exports no " +
                      DOBIBS_PLUGIN_ENTRY_SYMBOL +
                      " (define it extern \"C\" with DOBIBS_PLUGIN_EXPORT; docs/plugins.md)");
  }
  dobibs_plugin_entry_fn entry = nullptr;
  static_assert(sizeof(entry) == sizeof(sym));
  std::memcpy(&entry, &sym, sizeof entry);
  const dobibs_plugin* table = entry(DOBIBS_PLUGIN_ABI_VERSION);
  if (!table) {
    ::dlclose(handle);
    throw PluginError(path + ": the plug-in refused plug-in ABI version " +
                      std::to_string(DOBIBS_PLUGIN_ABI_VERSION) +
                      " (its entry point returned NULL): rebuild it against this installation's "
                      "include/dobibs/plugin.h");
  }
  if (table->abi_version != DOBIBS_PLUGIN_ABI_VERSION) {
    const auto v = table->abi_version;
    ::dlclose(handle);
    throw PluginError(path + ": built for plug-in ABI version " + std::to_string(v) +
                      ", this dobibs-sim speaks version " +
                      std::to_string(DOBIBS_PLUGIN_ABI_VERSION) +
                      ": rebuild it against this installation's include/dobibs/plugin.h");
  }
  if (table->struct_size < sizeof(dobibs_plugin)) {
    const auto n = table->struct_size;
    ::dlclose(handle);
    throw PluginError(path + ": malformed plug-in table: struct_size is " + std::to_string(n) +
                      ", expected at least " + std::to_string(sizeof(dobibs_plugin)));
  }
  try {
    auto p = std::make_shared<const LoadedPlugin>(path, handle, table, digest);
    c.loaded.emplace(key, p);
    return p;
  } catch (...) {
    ::dlclose(handle);
    throw;
  }
}

}  // namespace dobibs::plugin
