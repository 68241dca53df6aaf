// gdem/core/state_record.hpp — named tables of numbers: the exact continuation state of a
// simulation and of its parts, as a checkpoint keeps it (io/checkpoint.hpp).
//
// A table is a key, a kind (real, int or name), and rows x cols values. Reals are written in the
// shortest text that reads back to the same bits (std::to_chars), so a state survives the round
// trip exactly. A reader asks for a key with the shape it expects; a missing key, another shape
// or a value out of range throws parameter_error("checkpoint", "<source>:<line>: ...") naming the
// key and the line of its table.
#pragma once

#include "gdem/core/linalg.hpp"
#include "gdem/core/types.hpp"

#include <charconv>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace gdem {

template <scalar T>
class state_record {
public:
  enum class kind { real, integer, name };
  struct table {
    std::string key;
    kind k = kind::real;
    std::size_t rows = 0, cols = 0;
    std::vector<T> reals;
    std::vector<std::uint64_t> ints;
    std::string text;     ///< kind::name
    std::size_t line = 0; ///< where the table starts in its file (0: built in memory)
  };

  std::string source = "continuation"; ///< the file the record was read from
  std::vector<table> tables;

  void put(std::string key, std::size_t cols, std::vector<T> v) {
    table t{std::move(key), kind::real, cols ? v.size() / cols : 0, cols, std::move(v), {}, {}, 0};
    tables.push_back(std::move(t));
  }
  void put_ints(std::string key, std::size_t cols, std::vector<std::uint64_t> v) {
    table t{
        std::move(key), kind::integer, cols ? v.size() / cols : 0, cols, {}, std::move(v), {}, 0};
    tables.push_back(std::move(t));
  }
  void put_name(std::string key, std::string value) {
    tables.push_back(table{std::move(key), kind::name, 1, 1, {}, {}, std::move(value), 0});
  }
  void put_mat(std::string key, const mat3<T>& m) {
    std::vector<T> v(9);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        v[static_cast<std::size_t>(3 * i + j)] = m(i, j);
    put(std::move(key), 9, std::move(v));
  }
  void put_scalars(std::string key, std::vector<T> v) {
    const std::size_t n = v.size();
    put(std::move(key), n, std::move(v));
  }

  [[nodiscard]] bool has(const std::string& key) const { return find(key) != nullptr; }

  /// The reals of `key`, `cols` per row and `rows` rows (any count when rows == npos).
  [[nodiscard]] const std::vector<T>& reals(const std::string& key, std::size_t cols,
                                            std::size_t rows = npos) const {
    return shaped(key, kind::real, cols, rows).reals;
  }
  [[nodiscard]] const std::vector<std::uint64_t>& ints(const std::string& key, std::size_t cols,
                                                       std::size_t rows = npos) const {
    return shaped(key, kind::integer, cols, rows).ints;
  }
  [[nodiscard]] const std::string& name(const std::string& key) const {
    return shaped(key, kind::name, 1, 1).text;
  }
  [[nodiscard]] mat3<T> mat(const std::string& key) const {
    const std::vector<T>& v = reals(key, 9, 1);
    mat3<T> m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        m(i, j) = v[static_cast<std::size_t>(3 * i + j)];
    return m;
  }
  /// One integer of `key` (a 1 x 1 table) that must not exceed `limit`.
  [[nodiscard]] std::uint64_t
  count(const std::string& key,
        std::uint64_t limit = std::numeric_limits<std::uint64_t>::max()) const {
    const std::uint64_t v = ints(key, 1, 1)[0];
    if (v > limit)
      fail(key, "value " + std::to_string(v) + " above " + std::to_string(limit));
    return v;
  }
  /// Throws the record's error for `key`: "<source>:<line>: continuation key '<key>': what".
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    const table* t = find(key);
    throw parameter_error("checkpoint", source + ":" + std::to_string(t ? t->line : 0) +
                                            ": continuation key '" + key + "': " + what);
  }

  static constexpr std::size_t npos = std::size_t(-1);

  /// Shortest exact text of a real (reads back to the same bits).
  static std::string format(T x) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, x);
    return std::string(buf, r.ptr);
  }
  /// Parse a whole token as a real or an unsigned integer; false if it is not one.
  static bool parse(const std::string& s, T& out) {
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
  }
  static bool parse(const std::string& s, std::uint64_t& out) {
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc() && r.ptr == s.data() + s.size() && !s.empty();
  }

private:
  [[nodiscard]] const table* find(const std::string& key) const {
    for (const table& t : tables)
      if (t.key == key)
        return &t;
    return nullptr;
  }
  const table& shaped(const std::string& key, kind k, std::size_t cols, std::size_t rows) const {
    const table* t = find(key);
    if (t == nullptr)
      throw parameter_error("checkpoint", source + ": continuation key '" + key + "' is missing");
    if (t->k != k || t->cols != cols || (rows != npos && t->rows != rows))
      fail(key, "expected " +
                    std::string(k == kind::real      ? "real"
                                : k == kind::integer ? "int"
                                                     : "name") +
                    " " + (rows == npos ? std::string("<rows>") : std::to_string(rows)) + " " +
                    std::to_string(cols) + ", found " + std::to_string(t->rows) + " " +
                    std::to_string(t->cols));
    return *t;
  }
};

} // namespace gdem
