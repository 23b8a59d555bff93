// Scenarios <-> config trees: load (tree -> schema -> derived defaults -> cross-field checks)
// and dump, and the choice sections the tree rule needs (derived from the same schema). The
// schema is in scenario_schema.hpp and the core/*_params.hpp headers, the checks in
// scenario_checks.cpp.
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <utility>
#include <variant>

#include "dobibs/core/controller_plugin.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/io/config.hpp"
#include "scenario_schema.hpp"
#include "schema_digest.hpp"

namespace dobibs {

using namespace schema;

namespace schema {

namespace {
/// The path of a data file at `c`: a relative path is relative to the config file that names it
/// (to the working directory for --set); it is kept absolute, so that a dump loads back from
/// wherever it is saved.
std::string input_path(const ConfigNode& c, const std::string& key) {
  std::string path = node_to_string(c, key);
  if (!path.empty() && std::filesystem::path(path).is_relative()) {
    const bool in_file = !c.file.empty() && c.file[0] != '<' && c.file.rfind("--set", 0) != 0;
    const std::filesystem::path dir =
        in_file ? std::filesystem::path(c.file).parent_path() : std::filesystem::path();
    path = std::filesystem::absolute(dir / path).lexically_normal().string();
  }
  return path;
}
}  // namespace

void Reader::input(const char* key, std::string& path, WindSeries& data) {
  const ConfigNode* c = get(key);
  if (!c) return;
  path = input_path(*c, key_path(key));
  if (!path.empty()) data = load_wind_csv(path);
}

void Reader::input(const char* key, std::string& path, SampledPath& data) {
  const ConfigNode* c = get(key);
  if (!c) return;
  path = input_path(*c, key_path(key));
  if (!path.empty()) data = load_reference_csv(path);
}

void Reader::ChoiceRead::refuse_another_alternatives_key(const Reader& r, const std::string& key,
                                                         const ConfigNode& n) const {
  std::vector<std::string> owners;
  std::size_t owner = chosen;
  for (const auto& [name, a] : options) {
    const auto& k = (*keys)[a];
    if (a != chosen && std::find(k.begin(), k.end(), key) != k.end()) {
      owners.push_back(name);
      owner = a;
    }
  }
  if (owners.empty()) return;
  // "a key of the SE(3) law (controller.type se3), not of controller.type dob_ibs (the
  // backstepping laws)", the labels where the choice has them.
  const std::string tag = r.key_path(tag_key);
  const std::string theirs = tag + " " + join_names(owners), mine = tag + " " + chosen_name;
  const bool labelled = owner < labels.size() && chosen < labels.size();
  throw ConfigError(
      n.where() + ": " + r.key_path(key.c_str()) + ": a key of " +
      (labelled ? labels[owner] + " (" + theirs + ")" : theirs) + ", not of " +
      (labelled ? mine + " (" + labels[chosen] + ")" : mine) +
      ": only the chosen alternative's keys are read; expected one of: " + join_names(r.known()));
}

/// Collects the choice sections of a visit, with their dotted paths: for each one_of, the
/// options, the default tag, each alternative's keys and (at the end of its section) the
/// section's other keys. Every alternative is visited, so choices nested in one are found.
struct ChoiceLister : KeyLister {
  ChoiceLister(std::string p, std::vector<ChoiceSection>* o) : path(std::move(p)), out(o) {}
  std::string path;
  std::vector<ChoiceSection>* out;
  std::optional<std::size_t> mine;  // this level's entry in *out

  std::string child(const char* key) const { return path.empty() ? key : path + "." + key; }
  template <class S>
  void section(const char* key, S& s) {
    keys.emplace_back(key);
    ChoiceLister sub(child(key), out);
    visit(sub, s);
    sub.done();
  }
  template <class Tag, class Variant>
  void one_of(const char* key, Tag& tag, Variant&, const Choice<Tag>& choice) {
    keys.emplace_back(key);
    ChoiceSection c;
    c.path = path;
    c.tag = key;
    c.default_tag = choice.find(tag)->name;
    for (const auto& o : choice.options) c.options.emplace_back(o.name, o.alternative);
    c.alternative_keys = alternative_keys<Variant>();
    mine = out->size();
    out->push_back(std::move(c));
    for (std::size_t i = 0; i < std::variant_size_v<Variant>; ++i) {
      Variant a = make_alternative<Variant>(i);
      ChoiceLister nested(path, out);
      std::visit([&](auto& x) { visit_alternative(nested, x); }, a);
    }
  }
  void done() {
    if (mine) (*out)[*mine].common = keys;
  }
};

}  // namespace schema

const std::vector<ChoiceSection>& choice_sections() {
  static const std::vector<ChoiceSection> all = [] {
    std::vector<ChoiceSection> out;
    ChoiceLister top("", &out);
    Scenario s;
    visit_scenario(top, s);
    top.section("sitl", s.sitl);
    top.done();
    return out;
  }();
  return all;
}

const ChoiceSection* find_choice_section(const std::string& path) {
  for (const auto& c : choice_sections())
    if (c.path == path) return &c;
  return nullptr;
}

Scenario scenario_from_tree(const ConfigNode& root) {
  Scenario s;
  Locations loc;
  Reader r(root, "", loc);
  visit_scenario(r, s);
  read_sitl(r, s.sitl);
  r.finish();
  // Derived defaults, resolved before the checks (so that they are checked too) and so that
  // dump-config shows what runs.
  if (!s.controller.model.mass) s.controller.model.mass = s.vehicle.mass;
  if (!s.controller.model.inertia) s.controller.model.inertia = s.vehicle.inertia;
  if (!s.controller.model.gravity) s.controller.model.gravity = s.vehicle.gravity;
  if (auto* b = std::get_if<BacksteppingParams>(&s.controller.law); b && !b->initial_thrust) {
    b->initial_thrust = *s.controller.model.mass * *s.controller.model.gravity;
    if (!loc.count("controller.initial_thrust"))
      loc["controller.initial_thrust"] = loc.count("vehicle.gravity") ? loc["vehicle.gravity"] : "";
  }
  check_scenario_at(s, loc);
  if (!s.metrics.window_end) s.metrics.window_end = s.duration;
  return s;
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  ConfigNode tree = load_tree(path);
  apply_overrides(tree, overrides);
  return scenario_from_tree(tree);
}

const char* default_scenario_yaml() {
  static const std::string text = [] {
    Scenario s;
    return dump_scenario(s);
  }();
  return text.c_str();
}

Scenario default_scenario(const std::vector<std::string>& overrides) {
  ConfigNode tree = parse_yaml(default_scenario_yaml(), "<bundled paper scenario>");
  // The bundled scenario leaves derived defaults unset so that overrides of the vehicle carry
  // over to the controller's model, as they do for a file.
  apply_overrides(tree, overrides);
  return scenario_from_tree(tree);
}

ConfigNode scenario_tree(const Scenario& s) {
  return parse_yaml(dump_scenario(s), "<built-in scenario '" + s.name + "'>");
}

Scenario with_overrides(const Scenario& s, const std::vector<std::string>& overrides) {
  ConfigNode tree = scenario_tree(s);
  apply_overrides(tree, overrides);
  return scenario_from_tree(tree);
}

const std::vector<std::pair<const char*, ControllerParams::Type>>& controller_type_names() {
  return kControllerTypes;
}

namespace {
const KeyLister& scenario_key_list() {
  static const KeyLister list = [] {
    KeyLister l;
    Scenario s;
    visit_scenario(l, s);
    l.section("sitl", s.sitl);
    return l;
  }();
  return list;
}
}  // namespace

const std::vector<std::string>& scenario_sections() { return scenario_key_list().sections; }
const std::vector<std::string>& scenario_keys() { return scenario_key_list().keys; }

std::string dump_scenario(const Scenario& in) {
  Scenario s = in;
  YAML::Emitter e;
  e << YAML::BeginMap;
  Writer w(e);
  visit_scenario(w, s);
  write_sitl(w, s);
  w.flush();
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

std::uint64_t scenario_digest(const Scenario& in) {
  Scenario s = in;
  Digest d;
  visit_scenario(d, s);
  if (s.sitl.enabled) d.section("sitl", s.sitl);
  // A plug-in's parameters are in the tree; its code is the library's bytes.
  if (s.controller.type == ControllerParams::Type::kPlugin && s.controller.plugin().loaded)
    return derive_seed(d.value(), s.controller.plugin().loaded->content_digest());
  return d.value();
}

}  // namespace dobibs
