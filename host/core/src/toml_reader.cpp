// TOML getters with one error format (see toml_reader.hpp).
#include "ahrs/host/toml_reader.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <type_traits>

namespace ahrs::host {
namespace {

std::size_t line_at(const toml::node* n) {
  if (n == nullptr) return 0;
  const auto line = n->source().begin.line;
  return line > 0 ? static_cast<std::size_t>(line) : 0;
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array: {
      const std::size_t n_items = n.as_array()->size();
      return "an array of " + std::to_string(n_items);
    }
    default:
      return "a date/time";
  }
}

// The shortest text that reads back as `v` ("65535", "0.1", "4294.967295", "nan").
std::string number_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// A number node (integer or float) as a double, or the message why not.
Expected<double> number_of(const toml::node& n) {
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  if (const auto* f = n.as_floating_point()) {
    if (std::isfinite(f->get())) return f->get();
    return Error{StatusCode::kInvalidArgument,
                 "expected a finite number, got " + number_text(f->get())};
  }
  return Error{StatusCode::kInvalidArgument, "expected a number, got " + type_name(n)};
}

Expected<std::int64_t> integer_of(const toml::node& n) {
  if (const auto* i = n.as_integer()) return i->get();
  return Error{StatusCode::kInvalidArgument, "expected an integer, got " + type_name(n)};
}

// Element i of an array key: "key[i]".
std::string element_key(std::string_view key, std::size_t i) {
  return std::string(key) + "[" + std::to_string(i) + "]";
}

}  // namespace

std::string Range::text() const {
  std::string s;
  if (lo > -1e308) s += number_text(lo) + (lo_open ? " < " : " <= ");
  s += "value";
  if (hi < 1e308) s += std::string(hi_open ? " < " : " <= ") + number_text(hi);
  if (!unit.empty()) {
    s += ' ';
    s += unit;
  }
  return s;
}

std::string out_of_range_message(double v, const Range& range) {
  return "value " + number_text(v) + " out of range: expected " + range.text();
}

std::string choice_message(std::string_view got, std::span<const std::string_view> choices) {
  std::string s = "expected ";
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) s += i + 1 == choices.size() ? " or " : ", ";
    s += '"';
    s += choices[i];
    s += '"';
  }
  s += ", got \"";
  s += got;
  s += '"';
  return s;
}

// ---------------------------------------------------------------------------------------------

Expected<TomlDocument> TomlDocument::parse(std::string_view text, std::string_view source_name) {
  TomlDocument doc;
  doc.source_ = std::string(source_name);
  try {
    doc.table_ = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    return Error::at(StatusCode::kInvalidArgument, source_name,
                     static_cast<std::size_t>(e.source().begin.line), "",
                     "TOML syntax error: " + std::string(e.description()));
  }
  return doc;
}

Expected<TomlDocument> TomlDocument::load(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Error::at(StatusCode::kNotFound, path.string(), 0, "",
                     std::string("cannot open: ") + std::strerror(errno));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path.string());
}

TomlTable TomlDocument::root() const { return TomlTable(source_, table_, ""); }

// ---------------------------------------------------------------------------------------------

TomlTable::TomlTable(const std::string& source, const toml::table& table, std::string key)
    : source_(&source), table_(&table), key_(std::move(key)) {}

std::string TomlTable::key_of(std::string_view name) const {
  if (key_.empty()) return std::string(name);
  if (name.empty()) return key_;
  return key_ + "." + std::string(name);
}

std::size_t TomlTable::line_of(std::string_view name) const { return line_at(node(name)); }

Error TomlTable::error(std::string_view name, std::string_view what) const {
  return error_at(key_of(name), node(name), what);
}

Error TomlTable::error_at(std::string_view key, const toml::node* at, std::string_view what) const {
  return Error::at(StatusCode::kInvalidArgument, *source_, line_at(at), key, what);
}

Error TomlTable::missing(std::string_view name) const {
  // The line of the table it is missing from ([accel]); the root has none.
  return Error::at(StatusCode::kInvalidArgument, *source_, key_.empty() ? 0 : line_at(table_),
                   key_of(name), "missing (required)");
}

Expected<void> TomlTable::only(std::span<const std::string_view> known) const {
  for (const auto& [k, v] : *table_) {
    bool found = false;
    for (std::string_view n : known) found = found || n == k.str();
    if (found) continue;
    std::string list;
    for (std::string_view n : known) {
      if (!list.empty()) list += ", ";
      list += n;
    }
    return error_at(key_of(k.str()), &v, "unknown key (known here: " + list + ")");
  }
  return {};
}

Expected<std::optional<TomlTable>> TomlTable::table(std::string_view name) const {
  const toml::node* n = node(name);
  if (n == nullptr) return std::optional<TomlTable>{};
  if (const auto* t = n->as_table())
    return std::optional<TomlTable>{TomlTable(*source_, *t, key_of(name))};
  return error(name, "expected a table ([" + key_of(name) + "]), got " + type_name(*n));
}

Expected<TomlTable> TomlTable::required_table(std::string_view name) const {
  auto t = table(name);
  if (!t) return t.error();
  if (!*t) return missing(name);
  return **t;
}

namespace {
// A string or a boolean: the exact TOML type, else "expected WHAT, got TYPE".
template <typename T>
Expected<void> get_exact(const TomlTable& t, std::string_view name, T& out, const char* what) {
  const toml::node* n = t.node(name);
  if (n == nullptr) return {};
  if (auto v = n->value_exact<T>()) {
    out = *v;
    return {};
  }
  return t.error(name, std::string("expected ") + what + ", got " + type_name(*n));
}
}  // namespace

Expected<void> TomlTable::get(std::string_view name, std::string& out) const {
  return get_exact(*this, name, out, "a string");
}

Expected<void> TomlTable::get(std::string_view name, bool& out) const {
  return get_exact(*this, name, out, "true or false");
}

Expected<void> TomlTable::get(std::string_view name, double& out, const Range& range) const {
  const toml::node* n = node(name);
  if (n == nullptr) return {};
  auto v = number_of(*n);
  if (!v) return error(name, v.message());
  if (!range.contains(*v)) return error(name, out_of_range_message(*v, range));
  out = *v;
  return {};
}

Expected<void> TomlTable::get(std::string_view name, std::int64_t& out, const Range& range) const {
  const toml::node* n = node(name);
  if (n == nullptr) return {};
  auto v = integer_of(*n);
  if (!v) return error(name, v.message());
  if (!range.contains(static_cast<double>(*v))) {
    return error(name, out_of_range_message(static_cast<double>(*v), range));
  }
  out = *v;
  return {};
}

Expected<void> TomlTable::get_choice(std::string_view name,
                                     std::span<const std::string_view> choices,
                                     std::size_t& index) const {
  std::string s;
  if (auto r = get(name, s); !r || !has(name)) return r;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (choices[i] == s) {
      index = i;
      return {};
    }
  }
  return error(name, choice_message(s, choices));
}

namespace {

// Reads `n` as an array of exactly N elements, each through `element(node, key, index)`.
template <std::size_t N, typename F>
Expected<void> read_array(const TomlTable& t, std::string_view key, const toml::node& n,
                          const char* element_kind, F&& element) {
  const toml::array* a = n.as_array();
  if (a == nullptr || a->size() != N) {
    return t.error_at(
        key, &n,
        "expected an array of " + std::to_string(N) + " " + element_kind + ", got " + type_name(n));
  }
  for (std::size_t i = 0; i < N; ++i) {
    if (auto s = element((*a)[i], element_key(key, i), i); !s) return s;
  }
  return {};
}

// One number element in `range`.
Expected<double> number_element(const TomlTable& t, const toml::node& e, const std::string& key,
                                const Range& range) {
  auto v = number_of(e);
  if (!v) return t.error_at(key, &e, v.message());
  if (!range.contains(*v)) return t.error_at(key, &e, out_of_range_message(*v, range));
  return *v;
}

Expected<std::int64_t> integer_element(const TomlTable& t, const toml::node& e,
                                       const std::string& key, const Range& range) {
  auto v = integer_of(e);
  if (!v) return t.error_at(key, &e, v.message());
  if (!range.contains(static_cast<double>(*v))) {
    return t.error_at(key, &e, out_of_range_message(static_cast<double>(*v), range));
  }
  return *v;
}

// One element as T: a number (double) or an integer (any integral T), in `range`.
template <typename T>
Expected<T> element_as(const TomlTable& t, const toml::node& e, const std::string& key,
                       const Range& range) {
  if constexpr (std::is_floating_point_v<T>) {
    return number_element(t, e, key, range);
  } else {
    auto x = integer_element(t, e, key, range);
    if (!x) return x.error();
    return static_cast<T>(*x);
  }
}

// Three elements of `n` (standing at `key`) into `out`.
template <typename T>
Expected<void> read_triple(const TomlTable& t, const std::string& key, const toml::node& n,
                           const Range& range, std::array<T, 3>& out) {
  const char* kind = std::is_floating_point_v<T> ? "numbers" : "integers";
  return read_array<3>(t, key, n, kind,
                       [&](const toml::node& e, const std::string& k, std::size_t i) {
                         auto x = element_as<T>(t, e, k, range);
                         if (!x) return Expected<void>(x.error());
                         out[i] = *x;
                         return Expected<void>();
                       });
}

// `name` of `t` as an array of three (V = std::array<T, 3>) or three rows of three
// (V = std::array<std::array<T, 3>, 3>); absent: `out` unchanged; an error: `out` unchanged.
template <typename V>
Expected<void> get_array(const TomlTable& t, std::string_view name, const Range& range, V& out) {
  const toml::node* n = t.node(name);
  if (n == nullptr) return {};
  V v{};
  Expected<void> s;
  if constexpr (std::is_arithmetic_v<typename V::value_type>) {
    s = read_triple(t, t.key_of(name), *n, range, v);
  } else {
    s = read_array<3>(t, t.key_of(name), *n, "rows",
                      [&](const toml::node& row, const std::string& rk, std::size_t i) {
                        return read_triple(t, rk, row, range, v[i]);
                      });
  }
  if (s) out = v;
  return s;
}

}  // namespace

Expected<void> TomlTable::get(std::string_view name, std::array<double, 3>& out,
                              const Range& range) const {
  return get_array(*this, name, range, out);
}

Expected<void> TomlTable::get(std::string_view name, std::array<std::uint16_t, 3>& out,
                              const Range& range) const {
  return get_array(*this, name, range, out);
}

Expected<void> TomlTable::get(std::string_view name, std::array<std::array<double, 3>, 3>& out,
                              const Range& range) const {
  return get_array(*this, name, range, out);
}

Expected<void> TomlTable::get(std::string_view name, std::array<std::array<int, 3>, 3>& out,
                              const Range& range) const {
  return get_array(*this, name, range, out);
}

}  // namespace ahrs::host
