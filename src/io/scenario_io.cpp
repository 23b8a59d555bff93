// Scenarios <-> config trees: load (tree -> schema -> derived defaults -> cross-field checks)
// and dump. The schema is in scenario_schema.hpp, the checks in scenario_checks.cpp.
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <utility>
#include <variant>

#include "dobibs/io/config.hpp"
#include "scenario_schema.hpp"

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

void read_inertia(Reader& r, VehicleParams& p) {
  const ConfigNode* c = r.node().find("inertia");
  const bool tensor = c && c->kind == ConfigNode::Kind::kSeq && c->seq.size() == 3 &&
                      c->seq[0].kind == ConfigNode::Kind::kSeq;
  if (!tensor) {
    r("inertia", p.inertia, range(1e-7, 1e4));
    p.inertia_tensor.reset();
    return;
  }
  r.get("inertia");
  const std::string key = r.key_path("inertia");
  Mat3 J;
  for (int i = 0; i < 3; ++i) {
    const ConfigNode& row = c->seq[static_cast<std::size_t>(i)];
    const std::string rk = key + "[" + std::to_string(i) + "]";
    if (row.kind != ConfigNode::Kind::kSeq || row.seq.size() != 3)
      bad(row, rk, "a row of 3 numbers (inertia: 3 principal moments or a 3 x 3 matrix)");
    for (int j = 0; j < 3; ++j) {
      const ConfigNode& x = row.seq[static_cast<std::size_t>(j)];
      bool ok = false;
      J(i, j) = parse_double(x, &ok);
      if (!ok || !std::isfinite(J(i, j)) || std::abs(J(i, j)) > 1e4)
        bad(x, rk + "[" + std::to_string(j) + "]", "a number in [-1e4, 1e4] [kg m^2]");
    }
  }
  p.inertia_tensor = J;
  p.inertia = J.diagonal();
  p.geometry = true;
}

void write_inertia(Writer& w, YAML::Emitter& e, VehicleParams& p) {
  if (!p.inertia_tensor) {
    w("inertia", p.inertia);
    return;
  }
  e << YAML::Key << "inertia" << YAML::Value << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) {
    e << YAML::Flow << YAML::BeginSeq;
    for (int j = 0; j < 3; ++j) e << format_double((*p.inertia_tensor)(i, j));
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq;
}

void read_rotors(Reader& r, std::vector<RotorSpec>& rotors) {
  const ConfigNode* c = r.get("rotors");
  if (!c) return;
  rotors.clear();
  if (is_null(*c)) return;
  const std::string key = r.key_path("rotors");
  if (c->kind != ConfigNode::Kind::kSeq)
    bad(*c, key, "a list of rotors ({position: [x, y, z], spin: ccw | cw, ...} each)");
  for (std::size_t i = 0; i < c->seq.size(); ++i) {
    Reader sub(c->seq[i], key + "[" + std::to_string(i) + "]", r.locations());
    RotorSpec spec;
    visit(sub, spec);
    sub.finish();
    rotors.push_back(spec);
  }
}

void write_rotors(YAML::Emitter& e, std::vector<RotorSpec>& rotors) {
  e << YAML::Key << "rotors" << YAML::Value;
  if (rotors.empty()) {
    e << YAML::Null;
    return;
  }
  e << YAML::BeginSeq;
  Writer w(e);
  for (RotorSpec& spec : rotors) {
    e << YAML::BeginMap;
    visit(w, spec);
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
}

namespace {
/// The sequence at `key`, or null when absent or null (an empty list).
const ConfigNode* sequence(Reader& r, const char* key, const std::string& expected) {
  const ConfigNode* c = r.get(key);
  if (!c || is_null(*c)) return nullptr;
  if (c->kind != ConfigNode::Kind::kSeq) bad(*c, r.key_path(key), expected);
  return c;
}
double finite_number(const ConfigNode& n, const std::string& key) {
  bool ok = false;
  const double x = parse_double(n, &ok);
  if (!ok || !std::isfinite(x)) bad(n, key, "a finite number");
  return x;
}
}  // namespace

void read_points(Reader& r, const char* key, std::vector<Vec3>& out) {
  const ConfigNode* c = sequence(r, key, "a list of points [x, y, z] [m]");
  if (!r.node().find(key)) return;
  out.clear();
  if (!c) return;
  for (std::size_t i = 0; i < c->seq.size(); ++i) {
    const ConfigNode& p = c->seq[i];
    const std::string k = r.key_path(key) + "[" + std::to_string(i) + "]";
    if (p.kind != ConfigNode::Kind::kSeq || p.seq.size() != 3) bad(p, k, "a point [x, y, z] [m]");
    Vec3 v;
    for (int j = 0; j < 3; ++j)
      v[j] = finite_number(p.seq[static_cast<std::size_t>(j)], k + "[" + std::to_string(j) + "]");
    out.push_back(v);
  }
}
void write_points(YAML::Emitter& e, const char* key, std::vector<Vec3>& v) {
  e << YAML::Key << key << YAML::Value << YAML::BeginSeq;
  for (const Vec3& p : v)
    e << YAML::Flow << YAML::BeginSeq << format_double(p.x()) << format_double(p.y())
      << format_double(p.z()) << YAML::EndSeq;
  e << YAML::EndSeq;
}
void read_numbers(Reader& r, const char* key, std::vector<double>& out) {
  const ConfigNode* c = sequence(r, key, "a list of numbers");
  if (!r.node().find(key)) return;
  out.clear();
  if (!c) return;
  for (std::size_t i = 0; i < c->seq.size(); ++i)
    out.push_back(finite_number(c->seq[i], r.key_path(key) + "[" + std::to_string(i) + "]"));
}
void write_numbers(YAML::Emitter& e, const char* key, std::vector<double>& v) {
  e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double x : v) e << format_double(x);
  e << YAML::EndSeq;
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

}  // namespace dobibs