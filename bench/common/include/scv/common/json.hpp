#pragma once
// Minimal ordered JSON value and writer for summary files: objects keep insertion order (so files
// diff cleanly and are deterministic), non-finite numbers are written as null, strings are escaped.
#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace scv::common {

class Json {
 public:
  using Array = std::vector<Json>;
  using Object = std::vector<std::pair<std::string, Json>>;

  Json() = default;  // null
  Json(std::nullptr_t) {}
  Json(bool b) : v_(b) {}
  Json(double d) : v_(d) {}
  Json(int i) : v_(static_cast<double>(i)) {}
  Json(long i) : v_(static_cast<double>(i)) {}
  Json(long long i) : v_(static_cast<double>(i)) {}
  Json(unsigned i) : v_(static_cast<double>(i)) {}
  Json(unsigned long i) : v_(static_cast<double>(i)) {}
  Json(unsigned long long i) : v_(static_cast<double>(i)) {}
  Json(const char* s) : v_(std::string(s)) {}
  Json(std::string s) : v_(std::move(s)) {}
  Json(Array a) : v_(std::move(a)) {}

  static Json object() {
    Json j;
    j.v_ = Object{};
    return j;
  }
  static Json array() {
    Json j;
    j.v_ = Array{};
    return j;
  }

  bool isNull() const { return std::holds_alternative<std::monostate>(v_); }
  bool isObject() const { return std::holds_alternative<Object>(v_); }
  bool isArray() const { return std::holds_alternative<Array>(v_); }

  // Object member: inserted at the end if new (a null value turns into an object first).
  // std::logic_error on a non-object.
  Json& operator[](const std::string& key);
  // Sets key (replacing in place if present), returns *this for chaining.
  Json& set(const std::string& key, Json value);
  // Appends to an array (a null value turns into an array first). std::logic_error on a non-array.
  Json& push(Json value);
  std::size_t size() const;  // members/elements; 0 for scalars

  // indent > 0: pretty printed with that many spaces per level; 0: compact. No trailing newline.
  std::string dump(int indent = 2) const;

 private:
  void write(std::string& out, int indent, int level) const;
  std::variant<std::monostate, bool, double, std::string, Array, Object> v_;
};

std::string jsonEscape(const std::string& s);  // with the surrounding quotes

// Writes dump(2) + "\n" to path; std::runtime_error "<path>: <reason>" if it cannot (a partly
// written file is removed).
void writeJsonFile(const std::string& path, const Json& j);

}  // namespace scv::common
