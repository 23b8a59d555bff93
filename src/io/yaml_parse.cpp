// YAML text -> config tree within stated limits (docs/configuration.md, "Limits on input"): a
// hostile document (alias bombs, cycles, deep nesting, huge mappings, several documents) fails
// in bounded time and memory with a message naming the limit it hit.
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <sstream>
#include <unordered_set>

#include "dobibs/io/config.hpp"
#include "dobibs/io/input_file.hpp"

namespace dobibs {

namespace {

// Limits on a parsed document: a hostile file must fail in bounded time and memory with a
// message naming the limit, never expand without end.
constexpr size_t kMaxNodes = 100000;      // nodes per document after alias expansion
constexpr size_t kMaxDepth = 64;          // nesting levels of lists and mappings
constexpr size_t kMaxKeysPerMap = 10000;  // keys in one mapping

std::string mark_text(const std::string& file, const YAML::Mark& m) {
  if (m.line < 0) return file;
  return file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

/// What convert() has spent on one document, and the nodes on the current recursion path
/// (an alias that refers to one of its own ancestors is a cycle).
struct ConvertBudget {
  size_t nodes = 0;
  std::vector<YAML::Node> path;
};

/// A pass over the parser's events before YAML::Load builds the node graph: a mapping with too
/// many keys or too deep a nesting fails here, after reading only up to the offending key.
class LimitScan : public YAML::EventHandler {
 public:
  explicit LimitScan(std::string file) : file_(std::move(file)) {}
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t) override { child(m); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { child(m); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                const std::string&) override {
    child(m);
  }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    open(m, false);
  }
  void OnSequenceEnd() override { levels_.pop_back(); }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    open(m, true);
  }
  void OnMapEnd() override { levels_.pop_back(); }

 private:
  struct Level {
    bool map;
    size_t children;
  };
  void child(const YAML::Mark& m) {
    if (++nodes_ > kMaxNodes)
      throw ConfigError(mark_text(file_, m) + ": too many nodes: more than " +
                        std::to_string(kMaxNodes) + " in one document (limit)");
    if (levels_.empty()) return;
    Level& l = levels_.back();
    if (l.map && ++l.children > 2 * kMaxKeysPerMap)
      throw ConfigError(mark_text(file_, m) + ": too many keys: more than " +
                        std::to_string(kMaxKeysPerMap) + " in one mapping (limit)");
  }
  void open(const YAML::Mark& m, bool map) {
    child(m);
    if (levels_.size() >= kMaxDepth)
      throw ConfigError(mark_text(file_, m) + ": nesting too deep: more than " +
                        std::to_string(kMaxDepth) + " levels (limit)");
    levels_.push_back({map, 0});
  }
  std::string file_;
  std::vector<Level> levels_;
  size_t nodes_ = 0;
};

ConfigNode convert(const YAML::Node& y, const std::string& file, ConvertBudget& budget) {
  ConfigNode n;
  n.file = file;
  const auto mark = y.Mark();
  if (mark.line >= 0) {
    n.line = mark.line + 1;
    n.column = mark.column + 1;
  }
  if (++budget.nodes > kMaxNodes)
    throw ConfigError(mark_text(file, mark) + ": too many nodes: more than " +
                      std::to_string(kMaxNodes) + " after alias expansion (limit; an alias bomb?)");
  const bool container = y.Type() == YAML::NodeType::Sequence || y.Type() == YAML::NodeType::Map;
  if (container) {
    for (const auto& a : budget.path)
      if (a.is(y))
        throw ConfigError(mark_text(file, mark) +
                          ": an alias refers to a node containing it (recursive alias cycle)");
    if (budget.path.size() >= kMaxDepth)
      throw ConfigError(mark_text(file, mark) + ": nesting too deep: more than " +
                        std::to_string(kMaxDepth) + " levels (limit)");
    budget.path.push_back(y);
  }
  switch (y.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      n.kind = ConfigNode::Kind::kNull;
      break;
    case YAML::NodeType::Scalar:
      n.kind = ConfigNode::Kind::kScalar;
      n.scalar = y.Scalar();
      // An explicit "null"/"~" is a null; a quoted "null" stays a string.
      break;
    case YAML::NodeType::Sequence:
      n.kind = ConfigNode::Kind::kSeq;
      for (const auto& e : y) n.seq.push_back(convert(e, file, budget));
      break;
    case YAML::NodeType::Map: {
      n.kind = ConfigNode::Kind::kMap;
      std::unordered_set<std::string> seen;
      for (const auto& kv : y) {
        if (!kv.first.IsScalar())
          throw ConfigError(mark_text(file, kv.first.Mark()) +
                            ": a mapping key must be a plain name");
        const std::string key = kv.first.Scalar();
        // A key with a character that does not show (a byte-order mark pasted into the middle
        // of a file, a zero-width or no-break space, a control character) would be reported as
        // "unknown key 'duration' (did you mean 'duration'?)": name the character instead.
        if (const std::string shown = visible_text(key); shown != key)
          throw ConfigError(mark_text(file, kv.first.Mark()) + ": the key '" + shown +
                            "' contains an invisible or control character (shown as \\u{...} "
                            "or \\xNN); expected a plain name");
        if (!seen.insert(key).second)
          throw ConfigError(mark_text(file, kv.first.Mark()) + ": duplicate key '" + key + "'");
        if (seen.size() > kMaxKeysPerMap)
          throw ConfigError(mark_text(file, kv.first.Mark()) + ": too many keys: more than " +
                            std::to_string(kMaxKeysPerMap) + " in one mapping (limit)");
        ConfigNode value = convert(kv.second, file, budget);
        if (value.kind == ConfigNode::Kind::kNull) {
          // yaml-cpp places an empty value at the next token; the key's line is the one to show.
          const auto km = kv.first.Mark();
          value.line = km.line + 1;
          value.column = km.column + 1;
        }
        n.map.emplace_back(key, std::move(value));
      }
      break;
    }
  }
  if (container) budget.path.pop_back();
  return n;
}

}  // namespace

ConfigNode parse_yaml(const std::string& text, const std::string& file) {
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    LimitScan scan(file);
    parser.HandleNextDocument(scan);
    LimitScan rest(file);
    if (parser.HandleNextDocument(rest))
      throw ConfigError(file +
                        ": more than one YAML document ('---' after the first); a file or "
                        "--set value holds exactly one document");
    ConvertBudget budget;
    return convert(YAML::Load(text), file, budget);
  } catch (const YAML::DeepRecursion& e) {
    throw ConfigError(file + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": nesting too deep: more than " +
                      std::to_string(kMaxDepth) + " levels (limit)");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(file + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": YAML error: " + e.msg);
  }
}

std::size_t tree_bytes(const ConfigNode& n) {
  std::size_t b = sizeof(ConfigNode) + n.scalar.capacity() + n.file.capacity();
  for (const auto& [k, v] : n.map) b += k.capacity() + tree_bytes(v);
  for (const auto& v : n.seq) b += tree_bytes(v);
  return b;
}

}  // namespace dobibs
