// libFuzzer target for the YAML configuration loader (src/io/config.cpp).
//
// Every input is tried two ways:
//   1. as the text of a scenario file: parse_yaml, emit_node(_flow), scenario_from_tree;
//   2. as one `--set` override (key.path=value) applied to the bundled scenario's tree
//      (parse_yaml(default_scenario_yaml())), then scenario_from_tree.
// Bad input must be rejected with ConfigError and nothing else: any other exception (it escapes
// and libFuzzer reports it through std::terminate / abort), a crash, a sanitizer report, a hang
// or a leak is a finding. A scenario that is accepted must also survive the round trip the CLI
// relies on (dump_scenario's output loads back to a scenario that dumps to the same text).
//
// Build: scripts/hardening.sh (clang, -fsanitize=fuzzer,address,undefined; -DDOBIBS_FUZZ=ON).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "dobibs/io/config.hpp"

namespace {

using dobibs::ConfigError;
using dobibs::ConfigNode;

[[noreturn]] void finding(const char* what, const std::string& a, const std::string& b = {}) {
  std::fprintf(stderr, "\nFINDING: %s\n--- first ---\n%s\n--- second ---\n%s\n", what, a.c_str(),
               b.c_str());
  std::abort();
}

// An accepted scenario: its dump must load back and dump to the same text.
void check_round_trip(const dobibs::Scenario& s) {
  const std::string dump = dobibs::dump_scenario(s);
  std::string again;
  try {
    again = dobibs::dump_scenario(
        dobibs::scenario_from_tree(dobibs::parse_yaml(dump, "<dump of an accepted scenario>")));
  } catch (const ConfigError& e) {
    finding("the dump of an accepted scenario does not load back", dump, e.what());
  }
  if (again != dump) finding("dump -> load -> dump changes the scenario", dump, again);
}

void as_file(const std::string& text) {
  ConfigNode tree;
  try {
    tree = dobibs::parse_yaml(text, "<fuzz>");
  } catch (const ConfigError&) {
    return;
  }
  // Emitting is used for grid labels and dumps; it must not throw on any parsed tree.
  (void)dobibs::emit_node(tree);
  (void)dobibs::emit_node_flow(tree);
  try {
    check_round_trip(dobibs::scenario_from_tree(tree));
  } catch (const ConfigError&) {
  }
}

const ConfigNode& default_tree() {
  static const ConfigNode tree =
      dobibs::parse_yaml(dobibs::default_scenario_yaml(), "<bundled paper scenario>");
  return tree;
}

void as_override(const std::string& text) {
  ConfigNode tree = default_tree();
  try {
    dobibs::apply_override(tree, text);
    check_round_trip(dobibs::scenario_from_tree(tree));
  } catch (const ConfigError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // The bundled scenario itself must load (and round-trip) before anything else is tried.
  check_round_trip(dobibs::scenario_from_tree(default_tree()));
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  as_file(text);
  as_override(text);
  return 0;
}
