#include "scv/common/json.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "scv/common/csv.hpp"  // formatNumber
#include "scv/common/line_file.hpp"

namespace scv::common {

Json& Json::operator[](const std::string& key) {
  if (isNull()) v_ = Object{};
  auto* obj = std::get_if<Object>(&v_);
  if (!obj) throw std::logic_error("Json: operator[] on a non-object");
  for (auto& kv : *obj)
    if (kv.first == key) return kv.second;
  obj->emplace_back(key, Json());
  return obj->back().second;
}

Json& Json::set(const std::string& key, Json value) {
  (*this)[key] = std::move(value);
  return *this;
}

Json& Json::push(Json value) {
  if (isNull()) v_ = Array{};
  auto* arr = std::get_if<Array>(&v_);
  if (!arr) throw std::logic_error("Json: push on a non-array");
  arr->push_back(std::move(value));
  return *this;
}

std::size_t Json::size() const {
  if (auto* o = std::get_if<Object>(&v_)) return o->size();
  if (auto* a = std::get_if<Array>(&v_)) return a->size();
  return 0;
}

std::string jsonEscape(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);  // UTF-8 passes through unchanged
        }
    }
  }
  out += '"';
  return out;
}

void Json::write(std::string& out, int indent, int level) const {
  const auto newline = [&](int lvl) {
    if (indent > 0) {
      out += '\n';
      out.append(static_cast<std::size_t>(indent * lvl), ' ');
    }
  };
  if (isNull()) {
    out += "null";
  } else if (auto* b = std::get_if<bool>(&v_)) {
    out += *b ? "true" : "false";
  } else if (auto* d = std::get_if<double>(&v_)) {
    out += std::isfinite(*d) ? formatNumber(*d) : "null";  // JSON has no NaN/Inf
  } else if (auto* s = std::get_if<std::string>(&v_)) {
    out += jsonEscape(*s);
  } else if (auto* a = std::get_if<Array>(&v_)) {
    if (a->empty()) {
      out += "[]";
      return;
    }
    out += '[';
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (i) out += ',';
      newline(level + 1);
      (*a)[i].write(out, indent, level + 1);
    }
    newline(level);
    out += ']';
  } else if (auto* o = std::get_if<Object>(&v_)) {
    if (o->empty()) {
      out += "{}";
      return;
    }
    out += '{';
    for (std::size_t i = 0; i < o->size(); ++i) {
      if (i) out += ',';
      newline(level + 1);
      out += jsonEscape((*o)[i].first);
      out += indent > 0 ? ": " : ":";
      (*o)[i].second.write(out, indent, level + 1);
    }
    newline(level);
    out += '}';
  }
}

std::string Json::dump(int indent) const {
  std::string out;
  write(out, indent, 0);
  return out;
}

void writeJsonFile(const std::string& path, const Json& j) { writeWholeFile(path, j.dump(2) + "\n"); }

}  // namespace scv::common
