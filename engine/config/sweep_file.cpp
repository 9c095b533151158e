#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "overrides.hpp"
#include "table_reader.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/common/text.hpp"
#include "taxidyn/config/sweep.hpp"

namespace taxidyn::config {

namespace {

namespace fs = std::filesystem;


Axis readAxis(TableReader& r, std::size_t index, const toml::table& base, const std::string& base_file,
              bool zip_all) {
  Axis a;
  const bool has_key = r.has("key"), has_scale = r.has("scale");
  const std::string key = has_key ? r.text("key") : "";
  if (has_key && key.empty()) r.fail("key", "\"\"", "a key path, e.g. \"motion.speed\"");
  a.name = r.has("name") ? r.text("name") : key;
  if (a.name.empty())
    r.missing("name", "a name for the axis (the column of the table of peaks), or a key");
  if (a.name.find_first_of(",\"\n") != std::string::npos)
    r.fail("name", quote(a.name), "a name without commas, quotes or newlines (a CSV column)");
  a.group = zip_all ? std::string("zip") : (r.has("group") ? "group " + r.text("group") : "axis " + std::to_string(index));
  const int sources = (r.has("values") ? 1 : 0) + (r.has("range") ? 1 : 0) + (r.has("seeds") ? 1 : 0) +
                      (r.has("cases") ? 1 : 0);
  if (sources != 1)
    r.fail(sources == 0 ? "values" : "", sources == 0 ? "none" : std::to_string(sources) + " of them",
           "one of values, range, seeds or cases");
  if (has_key && has_scale) r.fail("scale", "scale with key", "either key (values set it) or scale (values multiply its keys)");

  if (r.has("cases")) {
    if (has_key || has_scale) r.fail("cases", "cases with key or scale", "cases alone: each names its overrides in set");
    for (TableReader& c : r.tables("cases", "a named case: {name = \"...\", set = {\"key\" = value, ...}}")) {
      AxisValue v;
      v.label = c.text("name");
      if (v.label.empty() || v.label.find_first_of(",\"\n") != std::string::npos)
        c.fail("name", quote(v.label), "a non-empty name without commas, quotes or newlines");
      for (const auto& [k, t] : c.overrideTable("set")) v.sets.push_back(k + "=" + t);
      c.finish();
      a.values.push_back(std::move(v));
    }
    if (a.values.empty()) r.fail("cases", "[]", "at least one case");
    r.finish();
    return a;
  }
  if (!has_key && !has_scale) r.missing("key", "the key path the axis sets (or scale, a list of keys it multiplies)");

  std::vector<double> numbers;
  std::vector<std::string> texts;
  if (r.has("values")) {
    if (has_scale) {
      numbers = r.reals("values", {Sign::Positive, ""});
    } else {
      texts = r.valueTexts("values");
    }
    if (numbers.empty() && texts.empty()) r.fail("values", "[]", "at least one value");
  } else if (r.has("range")) {
    TableReader g = r.table("range", "{from, to, count} or {from, to, step}");
    const double from = g.real("from", {}), to = g.real("to", {});
    if (g.has("count") == g.has("step")) g.fail("count", g.has("count") ? "count and step" : "neither", "count or step");
    int count = 0;
    if (g.has("count")) {
      count = g.integer("count", 1, 100000, "a number of values");
      if (count == 1 && from != to) g.fail("count", "1", "at least 2 values from " + shortest(from) + " to " + shortest(to));
    } else {
      const double step = g.real("step", {Sign::Positive, ""});
      const double n = std::floor((to - from) / step * (1 + 1e-12)) + 1;
      if (!(to >= from)) g.fail("to", shortest(to), "at least from = " + shortest(from) + " with a step");
      if (n > 100000) g.fail("step", shortest(step), "at most 100000 values");
      count = static_cast<int>(n);
      for (int i = 0; i < count; ++i) numbers.push_back(from + i * step);
    }
    if (numbers.empty()) {
      for (int i = 0; i < count; ++i)
        numbers.push_back(count == 1 ? from : i + 1 == count ? to : from + (to - from) * i / (count - 1));
    }
    g.finish();
  } else {
    TableReader g = r.table("seeds", "{first, count}: the integers first, first + 1, ...");
    const int first = g.integer("first", 0, kNoLimit, "a seed", 1);
    const int count = g.integer("count", 1, 100000, "a number of seeds");
    if (first > kNoLimit - count) g.fail("count", std::to_string(count), "seeds that stay below 2^31");
    for (int i = 0; i < count; ++i) texts.push_back(std::to_string(first + i));
    g.finish();
  }

  if (has_scale) {
    const std::vector<std::string> keys = r.texts("scale", "a numeric key of the base config");
    if (keys.empty()) r.fail("scale", "[]", "at least one key of the base config to multiply");
    if (!texts.empty()) r.fail("seeds", "seeds with scale", "factors in values or range");
    std::vector<double> base_values;
    for (std::size_t k = 0; k < keys.size(); ++k) {
      const toml::node* n = findKey(base, keys[k]);
      if (!n || !(n->is_integer() || n->is_floating_point()))
        r.failItem("scale", k, quote(keys[k]),
                   "a numeric key of the base config " + base_file + (n ? " (it is " + describe(*n) + ")" : " (it has none)"));
      base_values.push_back(n->is_integer() ? static_cast<double>(n->as_integer()->get()) : n->as_floating_point()->get());
    }
    for (double f : numbers) {
      AxisValue v;
      v.label = shortest(f);
      v.numeric = true;
      for (std::size_t k = 0; k < keys.size(); ++k) v.sets.push_back(keys[k] + "=" + floatText(base_values[k] * f));
      a.values.push_back(std::move(v));
    }
  } else {
    for (double f : numbers) texts.push_back(floatText(f));
    for (const std::string& t : texts) {
      AxisValue v;
      double d = 0;
      v.numeric = parseNumber(t, d) == Parsed::Finite;
      v.label = t.size() >= 2 && t.front() == '"' ? t.substr(1, t.size() - 2) : (v.numeric ? shortest(d) : t);
      v.sets.push_back(key + "=" + t);
      a.values.push_back(std::move(v));
    }
  }
  r.finish();
  return a;
}

}  // namespace

SweepSpec loadSweep(const std::string& path) {
  const std::string text = readConfigFile(path);
  const toml::table root = parseToml(text, path);
  const Source source{path, {}};
  TableReader r(root, "", source);
  SweepSpec s;
  s.file = path;
  const fs::path dir = fs::absolute(path).parent_path();
  const std::string base = r.text("base");
  s.base = (dir / base).lexically_normal().string();
  const std::string base_text = readConfigFile(s.base);
  const toml::table base_root = parseToml(base_text, s.base);
  const std::string out = r.text("output");
  if (out.empty()) r.fail("output", "\"\"", "a directory for the sweep's results");
  s.output = (dir / out).lexically_normal().string();
  s.history = static_cast<HistoryFormat>(r.choice("history", {"csv", "f64", "none"}, 0));
  const bool zip = r.choice("combine", {"product", "zip"}, 0) == 1;
  for (const auto& [k, t] : r.overrideTable("set")) s.sets.push_back(k + "=" + t);
  std::vector<TableReader> axes = r.tables("axis", "an axis: key (or scale, or cases), values (or range, seeds)");
  std::map<std::string, std::size_t> names, group_size;
  std::map<std::string, std::string> group_first;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    Axis a = readAxis(axes[i], i, base_root, s.base, zip);
    if (!names.emplace(a.name, i).second)
      throw ConfigError(path, "axis[" + std::to_string(i) + "].name",
                        "got " + quote(a.name) + ", the name of axis[" + std::to_string(names[a.name]) +
                            "] too; expected axes with different names (give one a name)");
    auto [it, fresh] = group_size.emplace(a.group, a.values.size());
    if (fresh) group_first[a.group] = a.name;
    if (it->second != a.values.size())
      throw ConfigError(path, zip ? "combine" : "axis[" + std::to_string(i) + "].group",
                        "axis " + a.name + " has " + std::to_string(a.values.size()) + " values and axis " +
                            group_first[a.group] + ", zipped with it, has " + std::to_string(it->second) +
                            "; expected zipped axes of the same length");
    s.axes.push_back(std::move(a));
  }
  r.finish();
  s.hash = fnv1a(text.data(), text.size());
  s.hash = fnv1a("\0", 1, s.hash);
  s.hash = fnv1a(base_text.data(), base_text.size(), s.hash);
  return s;
}

std::vector<SweepCase> expandCases(const SweepSpec& s) {
  // Groups in the order of their first axis; each group one "digit" of the case index.
  std::vector<std::string> groups;
  for (const Axis& a : s.axes) {
    if (std::find(groups.begin(), groups.end(), a.group) == groups.end()) groups.push_back(a.group);
  }
  std::vector<std::size_t> size(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (const Axis& a : s.axes) {
      if (a.group == groups[g]) size[g] = a.values.size();
    }
  }
  std::size_t total = 1;
  for (std::size_t n : size) total *= n;
  std::vector<SweepCase> cases;
  for (std::size_t i = 0; i < total; ++i) {
    // Digits of i, the last group fastest.
    std::vector<std::size_t> at(groups.size());
    std::size_t rest = i;
    for (std::size_t g = groups.size(); g-- > 0;) {
      at[g] = rest % size[g];
      rest /= size[g];
    }
    SweepCase c;
    c.index = static_cast<int>(i);
    char id[32];
    std::snprintf(id, sizeof id, "case-%04zu", i + 1);
    c.id = id;
    c.sets = s.sets;
    for (const Axis& a : s.axes) {
      const std::size_t g = static_cast<std::size_t>(std::find(groups.begin(), groups.end(), a.group) - groups.begin());
      const AxisValue& v = a.values[at[g]];
      c.labels.push_back(v.label);
      c.sets.insert(c.sets.end(), v.sets.begin(), v.sets.end());
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

}  // namespace taxidyn::config
