#include "overrides.hpp"

#include <string_view>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/text.hpp"
#include "toml_guard.hpp"

namespace taxidyn::config {

namespace {

constexpr const char* kSet = "--set";

// What trim removes around a key part or a bare-string value: spaces and tabs.
constexpr std::string_view kBlanks = " \t";

// The dotted key split into its parts; empty if any part is empty.
std::vector<std::string> splitKey(std::string_view key) {
  std::vector<std::string> parts;
  for (std::size_t from = 0;;) {
    const auto dot = key.find('.', from);
    const std::string_view part = trim(key.substr(from, dot == std::string_view::npos ? dot : dot - from), kBlanks);
    if (part.empty()) return {};
    parts.emplace_back(part);
    if (dot == std::string_view::npos) return parts;
    from = dot + 1;
  }
}

// True if `v` (trimmed) cannot be a TOML value: one starts with a digit, a sign, a
// quote or a bracket, or with one of the keywords true, false, inf and nan. Such text
// is a bare string without asking the parser, whose refusal is an exception (costly
// the first time in a static executable: the unwinder sorts its tables, ~2 ms here).
bool plainlyBare(std::string_view v) {
  if (v.empty()) return false;
  const char c = v.front();
  const bool letter = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
  if (!letter) return false;
  for (std::string_view k : {"true", "false", "inf", "nan"}) {
    if (v.starts_with(k)) return false;  // the parser decides ("true # note" is a boolean)
  }
  return true;
}

// VALUE as TOML ("v = VALUE"); text that is not one TOML value is a bare string.
toml::table parseValue(std::string_view text) {
  // Text that toml++ 3.3 cannot classify safely never reaches it (toml_guard.hpp): it
  // is taken as a bare string.
  const std::string line = "v = " + std::string(text);  // the guard reads it as the parser will
  if (!plainlyBare(trim(text, kBlanks)) && !findUnsafeCodePoint(line)) {
    try {
      toml::table t = toml::parse(line, std::string_view(kSet));
      if (t.size() == 1 && t.contains("v")) return t;
    } catch (const toml::parse_error&) {
      // not TOML: fall through to the bare string
    }
  }
  toml::table t;
  t.insert("v", std::string(trim(text, kBlanks)));
  return t;
}

// The table that will hold the last key part, creating missing ones on the way.
// `path`: the parent's key path as validation names it (an array entry by its index).
toml::table& parentTable(toml::table& root, const std::vector<std::string>& parts,
                         const std::string& override_text, Source& source, std::string& path) {
  toml::table* t = &root;
  path.clear();
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    path = joinKey(path, parts[i]);
    if (!t->contains(parts[i])) {
      t->insert(parts[i], toml::table{});
      source.notes[path] = " (table created by --set " + override_text + ")";
    }
    toml::node* n = t->get(parts[i]);
    if (n->is_array() && i + 2 < parts.size()) {
      // An array of tables with names (a stick model's nodes, elements, masses): the
      // next part names an entry.
      toml::array& a = *n->as_array();
      const std::string& name = parts[i + 1];
      std::size_t k = 0;
      toml::table* entry = namedEntry(a, name, &k);
      if (entry) path += "[" + std::to_string(k) + "]";
      if (!entry) {
        std::string names;
        for (const toml::node& e : a) {
          const toml::table* et = e.as_table();
          const toml::value<std::string>* en = et ? et->get_as<std::string>("name") : nullptr;
          if (en && names.size() < 200) names += (names.empty() ? "" : ", ") + printable(en->get());
        }
        throw ConfigError(kSet, override_text,
                          path + " has no entry named '" + printable(name) +
                              "'; expected KEY=VALUE with an entry's name after the array's key (" +
                              (names.empty() ? std::string("its entries have no names") : "names: " + names) + ")");
      }
      t = entry;
      ++i;
      continue;
    }
    if (!n->is_table())
      throw ConfigError(
          kSet, override_text,
          path + " is " + describe(*n) + ", not a table; expected KEY=VALUE with KEY inside a table");
    t = n->as_table();
  }
  return *t;
}

}  // namespace

toml::table* namedEntry(toml::array& a, std::string_view name, std::size_t* index) {
  for (std::size_t k = 0; k < a.size(); ++k) {
    toml::table* e = a[k].as_table();
    const toml::value<std::string>* en = e ? e->get_as<std::string>("name") : nullptr;
    if (en && en->get() == name) {
      if (index) *index = k;
      return e;
    }
  }
  return nullptr;
}

const toml::node* findKey(const toml::table& root, std::string_view key) {
  const std::vector<std::string> parts = splitKey(key);
  const toml::table* t = &root;
  for (std::size_t i = 0; t && i < parts.size(); ++i) {
    const toml::node* n = t->get(parts[i]);
    if (!n || i + 1 == parts.size()) return n;
    if (n->is_array() && i + 2 < parts.size()) {
      t = namedEntry(const_cast<toml::array&>(*n->as_array()), parts[++i]);  // read only
    } else {
      t = n->as_table();
    }
  }
  return nullptr;
}

void applyOverrides(toml::table& root, const std::vector<std::string>& overrides, Source& source) {
  for (const std::string& text : overrides) {
    const std::string s = printable(text);  // as messages show it
    const std::string_view raw = text;
    // Split at the first '=': TOML values may contain '=' themselves (strings).
    const auto eq = raw.find('=');
    const std::vector<std::string> parts =
        eq == std::string::npos ? std::vector<std::string>{} : splitKey(raw.substr(0, eq));
    if (parts.empty()) throw ConfigError(kSet, s, "expected KEY=VALUE");

    toml::table value = parseValue(raw.substr(eq + 1));
    const toml::node& v = *value.get("v");
    if (v.is_table()) throw ConfigError(kSet, s, "got a table; expected a scalar or array VALUE");

    std::string path;  // as validation messages will name it
    toml::table& parent = parentTable(root, parts, s, source, path);
    path = joinKey(path, parts.back());
    if (const toml::node* old = parent.get(parts.back()); old && old->is_table())
      throw ConfigError(kSet, s, path + " is a table; expected KEY to name a value inside it");
    parent.insert_or_assign(parts.back(), v);
    source.notes[path] = " (set on the command line)";
  }
}

}  // namespace taxidyn::config
