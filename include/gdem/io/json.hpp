// gdem/io/json.hpp — a small JSON value with ordered keys, for run metadata and summaries.
// Output only (readers use boost::property_tree). Numbers are written with 17 significant digits;
// non-finite numbers become null (JSON has no NaN).
#pragma once

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace gdem::io {

class json {
public:
  using object = std::vector<std::pair<std::string, json>>;
  using array = std::vector<json>;

  json() : v_(nullptr) {}
  json(std::nullptr_t) : v_(nullptr) {}
  json(bool b) : v_(b) {}
  json(double d) : v_(d) {}
  json(float d) : v_(static_cast<double>(d)) {}
  // Integers are kept exactly (a 64-bit seed is written with all its digits).
  json(int i) : v_(static_cast<long long>(i)) {}
  json(long i) : v_(static_cast<long long>(i)) {}
  json(long long i) : v_(i) {}
  json(unsigned i) : v_(static_cast<unsigned long long>(i)) {}
  json(unsigned long i) : v_(static_cast<unsigned long long>(i)) {}
  json(unsigned long long i) : v_(i) {}
  json(const char* s) : v_(std::string(s)) {}
  json(std::string s) : v_(std::move(s)) {}
  json(object o) : v_(std::make_shared<object>(std::move(o))) {}
  json(array a) : v_(std::make_shared<array>(std::move(a))) {}

  static json make_object() { return json(object{}); }
  static json make_array() { return json(array{}); }

  /// Object member access; inserts (keeping insertion order) if absent.
  json& operator[](const std::string& key) {
    if (std::holds_alternative<std::nullptr_t>(v_))
      v_ = std::make_shared<object>();
    auto& o = *std::get<std::shared_ptr<object>>(v_);
    for (auto& kv : o)
      if (kv.first == key)
        return kv.second;
    o.emplace_back(key, json());
    return o.back().second;
  }
  void push_back(json j) {
    if (std::holds_alternative<std::nullptr_t>(v_))
      v_ = std::make_shared<array>();
    std::get<std::shared_ptr<array>>(v_)->push_back(std::move(j));
  }

  void write(std::ostream& os, int indent = 0) const {
    const std::string pad(static_cast<std::size_t>(indent), ' ');
    const std::string pad2(static_cast<std::size_t>(indent + 2), ' ');
    if (std::holds_alternative<std::nullptr_t>(v_)) {
      os << "null";
    } else if (const bool* b = std::get_if<bool>(&v_)) {
      os << (*b ? "true" : "false");
    } else if (const double* d = std::get_if<double>(&v_)) {
      if (!std::isfinite(*d)) {
        os << "null";
      } else {
        char buf[40];
        std::snprintf(buf, sizeof buf, "%.17g", *d);
        os << buf;
      }
    } else if (const long long* i = std::get_if<long long>(&v_)) {
      os << *i;
    } else if (const unsigned long long* u = std::get_if<unsigned long long>(&v_)) {
      os << *u;
    } else if (const std::string* s = std::get_if<std::string>(&v_)) {
      write_string(os, *s);
    } else if (const auto* o = std::get_if<std::shared_ptr<object>>(&v_)) {
      if ((*o)->empty()) {
        os << "{}";
        return;
      }
      os << "{\n";
      for (std::size_t k = 0; k < (*o)->size(); ++k) {
        os << pad2;
        write_string(os, (**o)[k].first);
        os << ": ";
        (**o)[k].second.write(os, indent + 2);
        os << (k + 1 < (*o)->size() ? ",\n" : "\n");
      }
      os << pad << "}";
    } else if (const auto* a = std::get_if<std::shared_ptr<array>>(&v_)) {
      os << "[";
      for (std::size_t k = 0; k < (*a)->size(); ++k) {
        (**a)[k].write(os, indent + 2);
        if (k + 1 < (*a)->size())
          os << ", ";
      }
      os << "]";
    }
  }
  [[nodiscard]] std::string dump() const {
    std::ostringstream os;
    write(os);
    os << "\n";
    return os.str();
  }

private:
  static void write_string(std::ostream& os, const std::string& s) {
    os << '"';
    for (char c : s) {
      switch (c) {
      case '"':
        os << "\\\"";
        break;
      case '\\':
        os << "\\\\";
        break;
      case '\n':
        os << "\\n";
        break;
      case '\t':
        os << "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          os << buf;
        } else {
          os << c;
        }
      }
    }
    os << '"';
  }

  std::variant<std::nullptr_t, bool, double, long long, unsigned long long, std::string,
               std::shared_ptr<object>, std::shared_ptr<array>>
      v_;
};

} // namespace gdem::io
