#include "scv/common/config.hpp"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

namespace scv::common {

namespace {
std::string formatWhat(const std::string& file, const std::string& key, int line, const std::string& reason) {
  // file:line: key 'k': reason; without a source line (a --set value, a default, a whole-file
  // error) the ":0" is left out rather than naming a line that does not exist
  std::ostringstream os;
  os << file;
  if (line > 0) os << ":" << line;
  os << ": ";
  if (!key.empty()) os << "key '" << key << "': ";
  os << reason;
  return os.str();
}

// Rebuilds a node without source marks: values parsed from a --set string would otherwise carry
// positions inside that string, which would be misreported as lines of the config file.
YAML::Node withoutMarks(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar: {
      YAML::Node s(n.Scalar());
      return s;
    }
    case YAML::NodeType::Sequence: {
      YAML::Node s(YAML::NodeType::Sequence);
      for (const auto& e : n) s.push_back(withoutMarks(e));
      return s;
    }
    case YAML::NodeType::Map: {
      YAML::Node m(YAML::NodeType::Map);
      for (const auto& kv : n) m[kv.first.Scalar()] = withoutMarks(kv.second);
      return m;
    }
    default:
      return YAML::Node(YAML::NodeType::Null);
  }
}

bool validSegment(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

// yaml-cpp keeps the first of two equal keys of a map and drops the other without a word, so a
// scenario with `duration_s` twice would run with a value its author may not have meant.
void rejectDuplicateKeys(const YAML::Node& n, const std::string& file, const std::string& prefix) {
  if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) rejectDuplicateKeys(n[i], file, prefix + "[" + std::to_string(i) + "]");
    return;
  }
  if (!n.IsMap()) return;
  std::map<std::string, int> seen;  // key -> line of its first occurrence
  for (const auto& kv : n) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : std::string();
    const std::string path = prefix.empty() ? k : prefix + "." + k;
    const int line = lineOf(kv.first);
    if (kv.first.IsScalar()) {
      const auto [it, fresh] = seen.emplace(k, line);
      if (!fresh)
        throw ConfigError(file, path, line, "duplicate key (first at line " + std::to_string(it->second) + ")");
    }
    rejectDuplicateKeys(kv.second, file, path);
  }
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}
}  // namespace

ConfigError::ConfigError(std::string file_, std::string key_, int line_, std::string reason_)
    : std::runtime_error(formatWhat(file_, key_, line_, reason_)),
      file(std::move(file_)),
      key(std::move(key_)),
      line(line_),
      reason(std::move(reason_)) {}

int lineOf(const YAML::Node& n) {
  if (!n.IsDefined()) return 0;
  const YAML::Mark m = n.Mark();
  return m.is_null() ? 0 : m.line + 1;
}

YAML::Node loadYamlFile(const std::string& path) {
  // A directory opens as a stream and only fails on the first read, with the C++ library's words
  // instead of a file name; anything that is not a regular file is refused here.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw ConfigError(path, "", 0, "not a regular file");
  try {
    YAML::Node root = YAML::LoadFile(path);
    rejectDuplicateKeys(root, path, "");
    return root;
  } catch (const YAML::BadFile&) {
    throw ConfigError(path, "", 0, "cannot open file");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path, "", e.mark.is_null() ? 0 : e.mark.line + 1, "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, "", e.mark.is_null() ? 0 : e.mark.line + 1, "YAML error: " + e.msg);
  }
}

void applyOverride(YAML::Node& root, const std::string& assignment) {
  const std::string file = "--set";
  const auto eq = assignment.find('=');
  if (eq == std::string::npos) throw ConfigError(file, assignment, 0, "malformed override, expected key.path=value");
  const std::string key = trim(assignment.substr(0, eq));
  const std::string text = trim(assignment.substr(eq + 1));
  std::vector<std::string> segments;
  {
    std::size_t start = 0;
    while (true) {
      const auto dot = key.find('.', start);
      segments.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
  }
  for (const auto& s : segments)
    if (!validSegment(s))
      throw ConfigError(file, key, 0, "malformed key path (segments must be non-empty [A-Za-z0-9_-])");
  if (text.empty()) throw ConfigError(file, key, 0, "empty value");
  YAML::Node value;
  try {
    value = withoutMarks(YAML::Load(text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, key, 0, "cannot parse value '" + text + "': " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(file, key, 0, "the config root is not a map");
  // Node::operator= writes through to the referenced node; reset() rebinds the handle instead.
  YAML::Node cur;
  cur.reset(root);
  std::string walked;
  for (std::size_t i = 0; i + 1 < segments.size(); ++i) {
    walked += (i ? "." : "") + segments[i];
    YAML::Node next = cur[segments[i]];
    if (!next.IsDefined() || next.IsNull()) {
      cur[segments[i]] = YAML::Node(YAML::NodeType::Map);
      next = cur[segments[i]];
    } else if (!next.IsMap()) {
      throw ConfigError(file, key, 0, "'" + walked + "' is not a map");
    }
    cur.reset(next);
  }
  cur[segments.back()] = value;
}

// ---------------------------------------------------------------------------------------------

// Const lookup: yaml-cpp's non-const operator[] would insert placeholder entries into the map.
const YAML::Node ConfigReader::get(const std::string& key) const {
  const YAML::Node& n = state_->node;
  return n[key];
}

ConfigReader::ConfigReader(const YAML::Node& node, std::string file, std::string prefix)
    : state_(std::make_shared<State>()) {
  state_->file = std::move(file);
  state_->prefix = std::move(prefix);
  if (!node.IsDefined() || node.IsNull()) {
    state_->node = YAML::Node(YAML::NodeType::Map);
  } else if (!node.IsMap()) {
    throw ConfigError(state_->file, state_->prefix, scv::common::lineOf(node), "expected a map");
  } else {
    state_->node.reset(node);
  }
}

std::string ConfigReader::path(const std::string& key) const {
  return state_->prefix.empty() ? key : state_->prefix + "." + key;
}

int ConfigReader::lineOf(const std::string& key) const {
  const YAML::Node n = get(key);
  return scv::common::lineOf(n);
}

void ConfigReader::fail(const std::string& key, const std::string& reason) const {
  throw ConfigError(state_->file, path(key), lineOf(key), reason);
}

bool ConfigReader::has(const std::string& key) const {
  const YAML::Node n = get(key);
  return n.IsDefined();
}

void ConfigReader::skip(const std::string& key) { state_->used.insert(key); }

std::optional<std::string> ConfigReader::scalar(const std::string& key, const char* expected) {
  state_->used.insert(key);
  const YAML::Node n = get(key);
  if (!n.IsDefined()) return std::nullopt;
  if (n.IsNull()) fail(key, std::string("expected ") + expected + ", got an empty value");
  if (!n.IsScalar()) fail(key, std::string("expected ") + expected + ", got a " + (n.IsMap() ? "map" : "sequence"));
  return n.Scalar();
}

namespace {
bool parseDouble(const YAML::Node& n, double& out) {
  // yaml-cpp's own conversion (handles 1e3, .inf, .nan); "true" or "abc" fail.
  return YAML::convert<double>::decode(n, out);
}
}  // namespace

double ConfigReader::number(const std::string& key, std::optional<double> def) {
  auto s = scalar(key, "a number");
  if (!s) {
    if (!def) fail(key, "missing required key (a number)");
    return *def;
  }
  double v = 0;
  if (!parseDouble(get(key), v)) fail(key, "expected a number, got '" + *s + "'");
  if (!std::isfinite(v)) fail(key, "expected a finite number, got '" + *s + "'");
  return v;
}

double ConfigReader::positive(const std::string& key, std::optional<double> def) {
  const double v = number(key, def);
  if (!(v > 0)) fail(key, "must be > 0 (got " + std::to_string(v) + ")");
  return v;
}

double ConfigReader::nonNegative(const std::string& key, std::optional<double> def) {
  const double v = number(key, def);
  if (!(v >= 0)) fail(key, "must be >= 0 (got " + std::to_string(v) + ")");
  return v;
}

double ConfigReader::inOpenInterval(const std::string& key, double lo, double hi, std::optional<double> def) {
  const double v = number(key, def);
  if (!(v > lo && v < hi)) {
    std::ostringstream os;
    os << "must be in (" << lo << ", " << hi << ") (got " << v << ")";
    fail(key, os.str());
  }
  return v;
}

int ConfigReader::integer(const std::string& key, std::optional<int> def) {
  auto s = scalar(key, "an integer");
  if (!s) {
    if (!def) fail(key, "missing required key (an integer)");
    return *def;
  }
  int v = 0;
  if (!YAML::convert<int>::decode(get(key), v)) fail(key, "expected an integer, got '" + *s + "'");
  return v;
}

bool ConfigReader::boolean(const std::string& key, std::optional<bool> def) {
  auto s = scalar(key, "a boolean");
  if (!s) {
    if (!def) fail(key, "missing required key (a boolean)");
    return *def;
  }
  bool v = false;
  if (!YAML::convert<bool>::decode(get(key), v)) fail(key, "expected a boolean (true/false), got '" + *s + "'");
  return v;
}

std::string ConfigReader::string(const std::string& key, std::optional<std::string> def) {
  auto s = scalar(key, "a string");
  if (!s) {
    if (!def) fail(key, "missing required key (a string)");
    return *def;
  }
  return *s;
}

std::string ConfigReader::choice(const std::string& key, std::optional<std::string> def,
                                 std::initializer_list<std::string> allowed) {
  return choice(key, std::move(def), std::vector<std::string>(allowed));
}

std::string ConfigReader::choice(const std::string& key, std::optional<std::string> def,
                                 const std::vector<std::string>& allowed) {
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  auto s = scalar(key, ("one of: " + list).c_str());
  if (!s) {
    if (!def) fail(key, "missing required key (one of: " + list + ")");
    return *def;
  }
  for (const auto& a : allowed)
    if (*s == a) return *s;
  fail(key, "expected one of: " + list + ", got '" + *s + "'");
}

std::vector<double> ConfigReader::numbers(const std::string& key, std::optional<std::vector<double>> def,
                                          std::size_t size) {
  state_->used.insert(key);
  const YAML::Node n = get(key);
  std::vector<double> out;
  if (!n.IsDefined()) {
    if (!def) fail(key, "missing required key (a list of numbers)");
    out = *def;
  } else {
    if (!n.IsSequence()) fail(key, "expected a list of numbers, e.g. [1, 2]");
    for (std::size_t i = 0; i < n.size(); ++i) {
      double v = 0;
      if (!n[i].IsScalar() || !parseDouble(n[i], v) || !std::isfinite(v))
        fail(key, "element " + std::to_string(i) + " is not a finite number");
      out.push_back(v);
    }
  }
  if (size > 0 && out.size() != size)
    fail(key, "expected " + std::to_string(size) + " numbers, got " + std::to_string(out.size()));
  return out;
}

std::vector<std::string> ConfigReader::strings(const std::string& key, std::optional<std::vector<std::string>> def) {
  state_->used.insert(key);
  const YAML::Node n = get(key);
  if (!n.IsDefined()) {
    if (!def) fail(key, "missing required key (a list of strings)");
    return *def;
  }
  if (!n.IsSequence()) fail(key, "expected a list, e.g. [a, b]");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsScalar()) fail(key, "element " + std::to_string(i) + " is not a scalar");
    out.push_back(n[i].Scalar());
  }
  return out;
}

ConfigReader ConfigReader::child(const std::string& key) {
  state_->used.insert(key);
  const YAML::Node n = get(key);
  if (n.IsDefined() && !n.IsNull() && !n.IsMap()) fail(key, "expected a map");
  ConfigReader c(n.IsDefined() ? n : YAML::Node(), state_->file, path(key));
  state_->children.push_back(c.state_);
  return c;
}

void ConfigReader::rejectUnknown() const {
  for (const auto& kv : state_->node) {
    const std::string k = kv.first.Scalar();
    if (!state_->used.count(k)) throw ConfigError(state_->file, path(k), scv::common::lineOf(kv.first), "unknown key");
  }
  for (const auto& c : state_->children) ConfigReader(c).rejectUnknown();
}

}  // namespace scv::common
