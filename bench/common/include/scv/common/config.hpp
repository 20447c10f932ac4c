#pragma once
// Strict YAML configuration: loading with line-accurate errors, `--set a.b=value` overrides, and a
// reader that validates every value it hands out and rejects keys nobody asked for (a typo in a
// config must be an error, not a silently ignored default).
#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace scv::common {

// what() = "<file>:<line>: key '<key>': <reason>"  (line is 1-based, 0 when unknown, e.g. --set).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string key, int line, std::string reason);
  std::string file;
  std::string key;  // dotted path, e.g. "vehicle.sigma"; empty for whole-file errors
  int line;
  std::string reason;
};

// Parses a YAML file. Missing/unreadable file or a syntax error -> ConfigError (with the line).
YAML::Node loadYamlFile(const std::string& path);

// Applies "a.b.c=value" to root: value is parsed as a YAML scalar or flow collection
// ("3", "true", "[1, 2]", "{x: 1}"), missing maps on the path are created. A malformed assignment
// (no '=', empty key or path segment, a path through a non-map, unparsable value) -> ConfigError
// with file "--set". Values set this way carry no source line (reported as line 0).
void applyOverride(YAML::Node& root, const std::string& assignment);

// Reads one map level of a config. Every accessor marks its key as used; rejectUnknown() throws for
// any key of this map (and, recursively, of the children obtained with child()) that was not used.
// Accessors with a default return it when the key is absent; without one, absence is an error.
// A key present with a null value (`key:`) is an error, not "absent".
class ConfigReader {
 public:
  // node may be null/undefined (treated as an empty map); anything else but a map is an error.
  ConfigReader(const YAML::Node& node, std::string file, std::string prefix = "");

  double number(const std::string& key, std::optional<double> def = std::nullopt);       // finite
  double positive(const std::string& key, std::optional<double> def = std::nullopt);     // > 0
  double nonNegative(const std::string& key, std::optional<double> def = std::nullopt);  // >= 0
  // lo < value < hi (open interval), e.g. 0 < sigma < 1.
  double inOpenInterval(const std::string& key, double lo, double hi, std::optional<double> def = std::nullopt);
  int integer(const std::string& key, std::optional<int> def = std::nullopt);
  bool boolean(const std::string& key, std::optional<bool> def = std::nullopt);
  std::string string(const std::string& key, std::optional<std::string> def = std::nullopt);
  std::string choice(const std::string& key, std::optional<std::string> def,
                     std::initializer_list<std::string> allowed);
  std::string choice(const std::string& key, std::optional<std::string> def, const std::vector<std::string>& allowed);
  // A flow/block sequence of finite numbers; `size` (if > 0) is the required length.
  std::vector<double> numbers(const std::string& key, std::optional<std::vector<double>> def = std::nullopt,
                              std::size_t size = 0);

  // A flow/block sequence of scalars, as written.
  std::vector<std::string> strings(const std::string& key, std::optional<std::vector<std::string>> def = std::nullopt);

  // Sub-map `key` (absent -> empty reader, so defaults apply). Its keys are checked by this
  // reader's rejectUnknown().
  ConfigReader child(const std::string& key);
  bool has(const std::string& key) const;
  // Marks a key as used without reading it (for sections another component validates).
  void skip(const std::string& key);

  void rejectUnknown() const;

  // Throws ConfigError for `key` (its dotted path and line) with the given reason: for cross-key
  // checks such as "Rc must be > R".
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;

  // 1-based source line of `key`'s value (0 when absent or set by --set).
  int lineOf(const std::string& key) const;
  std::string path(const std::string& key) const;  // prefix + "." + key
  const std::string& file() const { return state_->file; }
  const YAML::Node& node() const { return state_->node; }

 private:
  struct State {
    YAML::Node node;
    std::string file;
    std::string prefix;
    std::set<std::string> used;
    std::vector<std::shared_ptr<State>> children;
  };
  explicit ConfigReader(std::shared_ptr<State> s) : state_(std::move(s)) {}
  // The scalar text of key (marks it used), or nullopt when absent; non-scalars -> error.
  const YAML::Node get(const std::string& key) const;
  std::optional<std::string> scalar(const std::string& key, const char* expected);
  std::shared_ptr<State> state_;
};

// 1-based line of a node (0 when it has no source position).
int lineOf(const YAML::Node& n);

}  // namespace scv::common
