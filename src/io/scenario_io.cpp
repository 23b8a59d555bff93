// Scenarios <-> config trees: load (tree -> schema -> derived defaults -> cross-field checks)
// and dump. The schema is in scenario_schema.hpp, the checks in scenario_checks.cpp.
#include <yaml-cpp/yaml.h>

#include <array>
#include <utility>
#include <variant>

#include "dobibs/io/config.hpp"
#include "scenario_schema.hpp"
#include "schema_digest.hpp"

namespace dobibs {

using namespace schema;

namespace schema {

namespace {
template <class P>
std::vector<std::string> keys_of_law() {
  KeyLister l;
  P p;
  visit_law(l, p);
  return l.keys;
}
template <std::size_t... I>
std::array<std::vector<std::string>, sizeof...(I)> all_law_keys(std::index_sequence<I...>) {
  return {keys_of_law<std::variant_alternative_t<I, ControllerLaw>>()...};
}
}  // namespace

std::vector<std::string> law_keys(std::size_t law_index) {
  static const auto keys =
      all_law_keys(std::make_index_sequence<std::variant_size_v<ControllerLaw>>{});
  return keys.at(law_index);
}

void wrong_law_key(const ConfigNode& n, const std::string& key, std::size_t key_law,
                   ControllerParams::Type type) {
  std::string owners;
  for (const ControllerEntry* e : controllers_of_law(key_law))
    owners += (owners.empty() ? "" : ", ") + std::string(e->name);
  const std::size_t chosen = controller_entry(type).law().index();
  throw ConfigError(n.where() + ": " + key + ": a key of " + kLawFamilies.at(key_law) +
                    " (controller.type " + owners + "), not of controller.type " + to_string(type) +
                    " (" + kLawFamilies.at(chosen) + "): only the chosen law's keys are read; " +
                    "expected one of the control loop's keys (type, mode, rate, discretisation, " +
                    "loop_rates, model) or " + join_names(law_keys(chosen)));
}

}  // namespace schema

void drop_other_law_keys(ConfigNode& controller, const ConfigNode& type) {
  if (controller.kind != ConfigNode::Kind::kMap || type.kind != ConfigNode::Kind::kScalar) return;
  const ControllerEntry* to = find_controller(type.scalar);
  if (!to) return;
  const std::vector<std::string> keep = law_keys(to->law().index());
  std::vector<std::string> drop;
  for (std::size_t f = 0; f < std::variant_size_v<ControllerLaw>; ++f)
    if (f != to->law().index())
      for (const auto& k : law_keys(f))
        if (std::find(keep.begin(), keep.end(), k) == keep.end()) drop.push_back(k);
  std::erase_if(controller.map, [&](const auto& kv) {
    return std::find(drop.begin(), drop.end(), kv.first) != drop.end();
  });
}

Scenario scenario_from_tree(const ConfigNode& root) {
  Scenario s;
  Locations loc;
  Reader r(root, "", loc);
  visit_top(r, s);
  read_variant(r, "trajectory", s.trajectory, kTrajectoryTypes);
  visit_rest(r, s);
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
  for (const auto& o : overrides) apply_override(tree, o);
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
  for (const auto& o : overrides) apply_override(tree, o);
  return scenario_from_tree(tree);
}

ConfigNode scenario_tree(const Scenario& s) {
  return parse_yaml(dump_scenario(s), "<built-in scenario '" + s.name + "'>");
}

Scenario with_overrides(const Scenario& s, const std::vector<std::string>& overrides) {
  ConfigNode tree = scenario_tree(s);
  for (const auto& o : overrides) apply_override(tree, o);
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
    visit_top(l, s);
    l.section("trajectory", s.trajectory);
    visit_rest(l, s);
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
  visit_top(w, s);
  write_variant(w, e, "trajectory", s.trajectory, kTrajectoryTypes);
  visit_rest(w, s);
  write_sitl(w, s);
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

std::uint64_t scenario_digest(const Scenario& in) {
  Scenario s = in;
  // The wind series is named by its content, not by where the file was found.
  s.wind.csv.path.clear();
  Digest d;
  visit_top(d, s);
  d.variant("trajectory", s.trajectory, kTrajectoryTypes);
  visit_rest(d, s);
  if (s.sitl.enabled) d.section("sitl", s.sitl);
  const WindSeries& w = s.wind.csv.series;
  d.data("wind.csv.t", w.t.data(), w.t.size() * sizeof(double));
  for (const Vec3& v : w.w) d.data("wind.csv.w", v.data(), 3 * sizeof(double));
  return d.value();
}

}  // namespace dobibs
