#include "table_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <utility>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/common/text.hpp"

namespace taxidyn::config {

// A float as TOML writes it: shortest round trip, with ".0" when it looks integral.
std::string floatText(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s = shortest(v);
  // Plain digits read better than 1e-04 while they stay short.
  char fixed[32];
  const auto res = std::to_chars(fixed, fixed + sizeof fixed, v, std::chars_format::fixed);
  if (s.find('e') != std::string::npos && res.ec == std::errc() && res.ptr - fixed <= 16)
    s.assign(fixed, res.ptr);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

namespace {

bool isBareKey(std::string_view key) {
  if (key.empty()) return false;
  return std::all_of(key.begin(), key.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}



const char* typeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

// A value of the wrong type, with its type: "12" (a string).
std::string typedText(const toml::node& node) {
  const std::string got = describe(node), type = typeName(node);
  return got == type ? got : got + " (" + type + ")";
}

std::string signText(Quantity q) {
  std::string s = q.sign == Sign::Positive      ? "a positive number"
                  : q.sign == Sign::NonNegative ? "a non-negative number"
                                                : "a finite number";
  if (*q.unit) s += std::string(" [") + q.unit + "]";
  return s;
}

std::string rangeText(int lo, int hi, std::string_view what) {
  std::string s = what.empty() ? std::string() : std::string(what) + ", ";
  s += "an integer ";
  // Large bounds are safety limits rather than the range: lead with the lower bound.
  s += hi >= (1 << 20) ? "of at least " + std::to_string(lo) + " (at most " + std::to_string(hi) + ")"
                      : std::to_string(lo) + ".." + std::to_string(hi);
  return s;
}

std::string optionsText(const std::vector<std::string_view>& options) {
  std::string s = "one of ";
  for (std::size_t i = 0; i < options.size(); ++i) s += (i ? ", " : "") + quote(options[i]);
  return s;
}

std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The note on `key_path` or on the nearest enclosing key that has one.
std::string noteFor(const Source& source, const std::string& key_path) {
  for (std::string p = key_path;;) {
    if (auto it = source.notes.find(p); it != source.notes.end()) return it->second;
    const auto cut = p.find_last_of(".[");
    if (cut == std::string::npos) return {};
    p.resize(cut);
  }
}

}  // namespace

std::string joinKey(std::string_view parent, std::string_view key) {
  std::string k = isBareKey(key) ? std::string(key) : quote(key);
  return parent.empty() ? k : std::string(parent) + "." + k;
}

std::string describe(const toml::node& node) {
  if (auto v = node.as_integer()) return std::to_string(v->get());
  if (auto v = node.as_floating_point()) return floatText(v->get());
  if (auto v = node.as_string()) return quote(v->get());
  if (auto v = node.as_boolean()) return v->get() ? "true" : "false";
  return typeName(node);
}

std::string printable(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7f) {
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0xf];
    } else {
      out += c;
    }
  }
  return out;
}

bool isIdentifier(std::string_view name) {
  const auto alpha = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; };
  if (name.empty() || !alpha(name.front())) return false;
  return std::all_of(name.begin(), name.end(), [&](char c) { return alpha(c) || (c >= '0' && c <= '9'); });
}

TableReader::TableReader(const toml::table& table, std::string path, const Source& source)
    : table_(table), path_(std::move(path)), source_(source) {}

TableReader::TableReader(toml::table&& table, std::string path, Source source)
    : owned_(std::make_shared<const toml::table>(std::move(table))),
      owned_source_(std::make_shared<const Source>(std::move(source))),
      table_(*owned_),
      path_(std::move(path)),
      source_(*owned_source_) {}

std::vector<std::string> TableReader::keys() const {
  std::vector<std::string> out;
  for (auto&& [k, v] : table_) out.emplace_back(k.str());
  return out;
}

const toml::node* TableReader::take(std::string_view key) {
  if (std::find(known_.begin(), known_.end(), key) == known_.end()) known_.emplace_back(key);
  return table_.get(key);
}

bool TableReader::has(std::string_view key) { return take(key) != nullptr; }

std::string TableReader::seen(std::string_view key, double fallback) const {
  if (const toml::node* n = table_.get(key)) return describe(*n);
  return floatText(fallback) + " (the default)";
}

void TableReader::raise(const std::string& key_path, const std::string& message) const {
  throw ConfigError(source_.file, key_path, message + noteFor(source_, key_path));
}

void TableReader::fail(std::string_view key, std::string_view got, std::string_view expected) const {
  const std::string key_path = key.empty() ? path_ : joinKey(path_, key);
  raise(key_path, "got " + std::string(got) + "; expected " + std::string(expected));
}

void TableReader::failItem(std::string_view key, std::size_t i, std::string_view got, std::string_view expected) const {
  raise(joinKey(path_, key) + "[" + std::to_string(i) + "]", "got " + std::string(got) + "; expected " + std::string(expected));
}

void TableReader::missing(std::string_view key, std::string_view expected) const {
  // A present key nobody asked for that is one or two edits away is probably this one.
  std::string hint;
  for (auto&& [k, v] : table_) {
    const bool asked = std::find(known_.begin(), known_.end(), k.str()) != known_.end();
    if (!asked && editDistance(k.str(), key) <= 2) hint = " (found " + quote(k.str()) + ", a misspelling?)";
  }
  raise(joinKey(path_, key), "missing" + hint + "; expected " + std::string(expected));
}

void TableReader::wrongType(std::string_view key, const toml::node& node, std::string_view expected) const {
  fail(key, typedText(node), expected);
}

void TableReader::finish() const {
  for (auto&& [k, v] : table_) {
    if (std::find(known_.begin(), known_.end(), k.str()) != known_.end()) continue;
    std::string expected = "one of ";
    for (std::size_t i = 0; i < known_.size(); ++i) expected += (i ? ", " : "") + joinKey("", known_[i]);
    raise(joinKey(path_, k.str()), "unknown key; expected " + expected);
  }
}

double TableReader::checkedReal(std::string_view key, const toml::node& node, Quantity q) const {
  double v;
  if (auto i = node.as_integer()) {
    v = static_cast<double>(i->get());
  } else if (auto f = node.as_floating_point()) {
    v = f->get();
  } else {
    wrongType(key, node, signText(q));
  }
  if (!std::isfinite(v)) fail(key, describe(node), "a finite number");
  if (std::abs(v) > kMaxMagnitude) fail(key, describe(node), "a number of magnitude at most 1e50");
  const bool ok = q.sign == Sign::Positive ? v > 0 : q.sign == Sign::NonNegative ? v >= 0 : true;
  if (!ok) fail(key, describe(node), signText(q));
  return v;
}

double TableReader::real(std::string_view key, Quantity q) {
  const toml::node* n = take(key);
  if (!n) missing(key, signText(q));
  return checkedReal(key, *n, q);
}

double TableReader::real(std::string_view key, Quantity q, double fallback) {
  const toml::node* n = take(key);
  return n ? checkedReal(key, *n, q) : fallback;
}

std::vector<double> TableReader::reals(std::string_view key, Quantity q) {
  const toml::node* n = take(key);
  if (!n) return {};
  if (!n->is_array()) wrongType(key, *n, "an array of numbers, each " + signText(q));
  std::vector<double> out;
  for (std::size_t i = 0; i < n->as_array()->size(); ++i) {
    try {
      out.push_back(checkedReal(key, *n->as_array()->get(i), q));
    } catch (const ConfigError& e) {
      throw ConfigError(e.file(), joinKey(path_, key) + "[" + std::to_string(i) + "]", e.detail());
    }
  }
  return out;
}

namespace {

// A value as TOML text that reads back as the same value: floats at shortest round
// trip (with ".0" where that alone would read as an integer), strings quoted. Empty
// for what is not a scalar or an array of them.
std::string valueText(const toml::node& n) {
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* f = n.as_floating_point()) return floatText(f->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* str = n.as_string()) return quote(str->get());
  if (const auto* a = n.as_array()) {
    std::string t = "[";
    for (std::size_t i = 0; i < a->size(); ++i) {
      const std::string item = (*a)[i].is_array() ? "" : valueText((*a)[i]);
      if (item.empty()) return "";
      t += (i ? ", " : "") + item;
    }
    return t + "]";
  }
  return "";
}

}  // namespace

std::vector<std::string> TableReader::valueTexts(std::string_view key) {
  const toml::node* n = take(key);
  if (!n) return {};
  if (!n->is_array()) wrongType(key, *n, "an array of values");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n->as_array()->size(); ++i) {
    const toml::node& item = *n->as_array()->get(i);
    out.push_back(valueText(item));
    if (out.back().empty()) failItem(key, i, describe(item), "a number, a string, a boolean or an array of them");
  }
  return out;
}

std::vector<std::string> TableReader::texts(std::string_view key, std::string_view what) {
  const toml::node* n = take(key);
  if (!n) return {};
  if (!n->is_array()) wrongType(key, *n, "an array of strings: " + std::string(what));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n->as_array()->size(); ++i) {
    const toml::node& item = *n->as_array()->get(i);
    if (!item.is_string()) failItem(key, i, describe(item), "a string: " + std::string(what));
    out.push_back(item.as_string()->get());
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> TableReader::overrideTable(std::string_view key) {
  const toml::node* n = take(key);
  if (!n) return {};
  if (!n->is_table()) wrongType(key, *n, "a table of overrides, {\"dotted.key\" = value, ...}");
  std::vector<std::pair<std::string, std::string>> out;
  auto walk = [&](auto&& self, const toml::table& t, const std::string& prefix) -> void {
    for (const auto& [k, v] : t) {
      const std::string name = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (const auto* sub = v.as_table()) {
        self(self, *sub, name);
        continue;
      }
      const std::string text = valueText(v);
      if (text.empty()) raise(joinKey(joinKey(path_, key), name), "got " + describe(v) + "; expected a number, a string, a boolean or an array of them");
      out.emplace_back(name, text);
    }
  };
  walk(walk, *n->as_table(), "");
  return out;
}

int TableReader::checkedInteger(const std::string& key_path, const toml::node& node, int lo, int hi,
                                std::string_view what) const {
  const auto* i = node.as_integer();
  if (!i) raise(key_path, "got " + typedText(node) + "; expected " + rangeText(lo, hi, what));
  const std::int64_t v = i->get();
  if (v < lo || v > hi) raise(key_path, "got " + describe(node) + "; expected " + rangeText(lo, hi, what));
  return static_cast<int>(v);
}

int TableReader::integer(std::string_view key, int lo, int hi, std::string_view what) {
  const toml::node* n = take(key);
  if (!n) missing(key, rangeText(lo, hi, what));
  return checkedInteger(joinKey(path_, key), *n, lo, hi, what);
}

int TableReader::integer(std::string_view key, int lo, int hi, std::string_view what, int fallback) {
  if (const toml::node* n = take(key)) return checkedInteger(joinKey(path_, key), *n, lo, hi, what);
  // A default can be out of range for a small model (mode counts): say so.
  if (fallback < lo || fallback > hi)
    fail(key, std::to_string(fallback) + " (the default)", rangeText(lo, hi, what));
  return fallback;
}

std::string TableReader::text(std::string_view key) {
  const toml::node* n = take(key);
  if (!n) missing(key, "a string");
  if (!n->is_string()) wrongType(key, *n, "a string");
  return std::string(n->as_string()->get());
}

bool TableReader::boolean(std::string_view key, bool fallback) {
  const toml::node* n = take(key);
  if (!n) return fallback;
  if (!n->is_boolean()) wrongType(key, *n, "true or false");
  return n->as_boolean()->get();
}

std::size_t TableReader::choice(std::string_view key, const std::vector<std::string_view>& options) {
  if (!table_.get(key)) missing(key, optionsText(options));
  return choice(key, options, 0);
}

std::size_t TableReader::choice(std::string_view key, const std::vector<std::string_view>& options,
                                std::size_t fallback) {
  const toml::node* n = take(key);
  if (!n) return fallback;
  if (!n->is_string()) wrongType(key, *n, optionsText(options));
  const auto it = std::find(options.begin(), options.end(), n->as_string()->get());
  if (it == options.end()) fail(key, describe(*n), optionsText(options));
  return static_cast<std::size_t>(it - options.begin());
}

std::vector<int> TableReader::integers(std::string_view key, int lo, int hi, std::string_view what,
                                       std::vector<int> fallback) {
  const toml::node* n = take(key);
  if (!n) return fallback;
  const std::string expected = "an array without repeats, each " + rangeText(lo, hi, what);
  if (!n->is_array()) wrongType(key, *n, expected);
  std::vector<int> out;
  for (std::size_t i = 0; i < n->as_array()->size(); ++i) {
    const std::string item = joinKey(path_, key) + "[" + std::to_string(i) + "]";
    const int v = checkedInteger(item, *n->as_array()->get(i), lo, hi, what);
    if (std::find(out.begin(), out.end(), v) != out.end())
      raise(item, "got " + std::to_string(v) + " again; expected " + expected);
    out.push_back(v);
  }
  return out;
}

std::vector<std::size_t> TableReader::choices(std::string_view key,
                                              const std::vector<std::string_view>& options,
                                              std::vector<std::size_t> fallback) {
  const toml::node* n = take(key);
  if (!n) return fallback;
  const std::string expected = "an array of strings without repeats, each " + optionsText(options);
  if (!n->is_array()) wrongType(key, *n, expected);
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < n->as_array()->size(); ++i) {
    const std::string item = joinKey(path_, key) + "[" + std::to_string(i) + "]";
    const toml::node& e = *n->as_array()->get(i);
    const auto it =
        e.is_string() ? std::find(options.begin(), options.end(), e.as_string()->get()) : options.end();
    const auto k = static_cast<std::size_t>(it - options.begin());
    if (it == options.end()) raise(item, "got " + describe(e) + "; expected " + optionsText(options));
    if (std::find(out.begin(), out.end(), k) != out.end())
      raise(item, "got " + describe(e) + " again; expected " + expected);
    out.push_back(k);
  }
  return out;
}

const toml::table* TableReader::subtable(std::string_view key, std::string_view what) {
  const toml::node* n = take(key);
  if (n && !n->is_table()) wrongType(key, *n, what);
  return n ? n->as_table() : nullptr;
}

TableReader TableReader::table(std::string_view key, std::string_view what) {
  const toml::table* t = subtable(key, what);
  if (!t) missing(key, what);
  return TableReader(*t, joinKey(path_, key), source_);
}

std::vector<TableReader> TableReader::tables(std::string_view key, std::string_view what) {
  std::vector<TableReader> out;
  const toml::node* n = take(key);
  if (!n) return out;
  if (!n->is_array()) wrongType(key, *n, what);
  const toml::array& a = *n->as_array();
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string item = joinKey(path_, key) + "[" + std::to_string(i) + "]";
    if (!a.get(i)->is_table()) raise(item, "got " + describe(*a.get(i)) + "; expected " + std::string(what));
    out.emplace_back(*a.get(i)->as_table(), item, source_);
  }
  return out;
}

bool TableReader::isText(std::string_view key) const {
  const toml::node* n = table_.get(key);
  return n && n->is_string();
}

TableReader TableReader::optionalTable(std::string_view key, std::string_view what) {
  static const toml::table kEmpty;
  const toml::table* t = subtable(key, what);
  return TableReader(t ? *t : kEmpty, joinKey(path_, key), source_);
}

}  // namespace taxidyn::config
