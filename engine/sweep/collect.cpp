// The table of peaks: every done case's summary merged, in case order, so that the
// same cases give the same bytes wherever they ran.
#include <nlohmann/json.hpp>

#include "case_files.hpp"
#include "taxidyn/common/atomic_file.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/common/text.hpp"
#include "taxidyn/sweep/sweep.hpp"

namespace taxidyn::sweep {

namespace {

using json = nlohmann::ordered_json;  // keeps the summary's order (gears in the run's order)

// A CSV field: quoted when it holds a comma, a quote or a line break.
std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string num(const json& v) { return v.is_number() ? shortest(v.get<double>()) : ""; }

struct Extreme {
  double value = 0, time = 0;
  const json* x = nullptr;       // gear → runway position at that step
  const json* values = nullptr;  // every channel at that step
};

Extreme extreme(const json& ch, const char* which) {
  Extreme e;
  e.value = ch.value(which, 0.0);
  e.time = ch.value(std::string("t_") + which, 0.0);
  const auto at = ch.find(std::string("at_") + which);
  if (at != ch.end() && at->is_object()) {
    if (auto x = at->find("x"); x != at->end() && x->is_object()) e.x = &*x;
    if (auto v = at->find("values"); v != at->end() && v->is_array()) e.values = &*v;
  }
  return e;
}

}  // namespace

int collect(const config::SweepSpec& s, const std::vector<config::SweepCase>& cases) {
  // The channel order and gears: the first done case's; every other must have the same.
  std::vector<json> summaries(cases.size());
  std::vector<bool> done(cases.size());
  std::vector<std::string> channels, gears;
  int missing = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    done[i] = caseDone(s, cases[i]);
    if (!done[i]) {
      ++missing;
      continue;
    }
    summaries[i] = json::parse(readText(caseDir(s, cases[i]) + "/summary.json"), nullptr, false);
    const json& ch = summaries[i]["channels"];
    std::vector<std::string> names;
    if (auto order = summaries[i].find("channel_order"); order != summaries[i].end() && order->is_array()) {
      for (const json& n : *order) names.push_back(n.get<std::string>());
    } else {
      for (const auto& [k, v] : ch.items()) names.push_back(k);
    }
    if (channels.empty()) {
      channels = names;
      if (!names.empty()) {
        const Extreme e = extreme(ch[names.front()], "max");
        if (e.x)
          for (const auto& [g, v] : e.x->items()) gears.push_back(g);
      }
    } else if (names != channels) {
      throw ConfigError(caseDir(s, cases[i]) + "/summary.json", "channels",
                        "other channels than " + cases.front().id +
                            "'s; expected every case of a sweep to have the same channels (an axis changed the outputs)");
    }
  }

  // peaks.csv: a row per case, channel and extreme, with the other channels at that step.
  std::string csv = "case";
  for (const config::Axis& a : s.axes) csv += "," + csvField(a.name);
  csv += ",channel,extreme,value,time";
  for (const std::string& g : gears) csv += ",x_" + csvField(g);
  for (const std::string& c : channels) csv += "," + csvField(c);
  csv += "\n";
  struct Env {
    double max = 0, min = 0, t_max = 0, t_min = 0;
    int max_case = -1, min_case = -1;
  };
  std::vector<Env> env(channels.size());
  std::string cases_json;
  for (size_t i = 0; i < cases.size(); ++i) {
    const config::SweepCase& c = cases[i];
    cases_json += std::string(i ? ",\n" : "\n") + "    {\"id\": " + quote(c.id) + ", \"labels\": " + quotedList(c.labels) +
                  ", \"overrides\": " + quotedList(c.sets);
    if (!done[i]) {
      const json ex = json::parse(readText(caseDir(s, c) + "/exit.json"), nullptr, false);
      const bool ran = ex.is_object();
      cases_json += std::string(", \"status\": ") + (ran ? "\"failed\"" : "\"not run\"");
      if (ran)
        cases_json += ", \"exit\": " + std::to_string(ex.value("status", -1)) +
                      ", \"message\": " + quote(ex.value("message", std::string()));
      cases_json += "}";
      continue;
    }
    cases_json += ", \"status\": \"done\", \"peaks\": {";
    const json& ch = summaries[i]["channels"];
    for (size_t k = 0; k < channels.size(); ++k) {
      const json& cj = ch[channels[k]];
      cases_json += std::string(k ? ",\n" : "\n") + "      " + quote(channels[k]) + ": {";
      for (const char* which : {"max", "min"}) {
        const Extreme e = extreme(cj, which);
        csv += c.id;
        for (const std::string& l : c.labels) csv += "," + csvField(l);
        csv += "," + csvField(channels[k]) + "," + which + "," + shortest(e.value) + "," + shortest(e.time);
        std::string xs, vs;
        for (const std::string& g : gears) {
          const std::string v = e.x && e.x->contains(g) ? num((*e.x)[g]) : "";
          csv += "," + v;
          xs += std::string(xs.empty() ? "" : ", ") + quote(g) + ": " + (v.empty() ? "null" : v);
        }
        for (size_t j = 0; j < channels.size(); ++j) {
          const std::string v = e.values && j < e.values->size() ? num((*e.values)[j]) : "";
          csv += "," + v;
          vs += std::string(j ? ", " : "") + (v.empty() ? "null" : v);
        }
        csv += "\n";
        cases_json += std::string(which[1] == 'a' ? "" : ", ") + "\"" + which + "\": " + shortest(e.value) + ", \"t_" +
                      which + "\": " + shortest(e.time) + ", \"x_" + which + "\": {" + xs + "}, \"at_" + which + "\": [" +
                      vs + "]";
        Env& en = env[k];
        if (which[1] == 'a' && (en.max_case < 0 || e.value > en.max)) en = {e.value, en.min, e.time, en.t_min, static_cast<int>(i), en.min_case};
        if (which[1] == 'i' && (en.min_case < 0 || e.value < en.min)) {
          en.min = e.value;
          en.t_min = e.time;
          en.min_case = static_cast<int>(i);
        }
      }
      cases_json += "}";
    }
    cases_json += "\n    }}";
  }

  // The envelope: per channel the largest max and the smallest min, and the case of each.
  std::string env_csv = "channel,max,max_case,max_time,min,min_case,min_time\n", env_json;
  for (size_t k = 0; k < channels.size(); ++k) {
    const Env& e = env[k];
    if (e.max_case < 0) continue;
    const std::string mc = cases[e.max_case].id, nc = cases[e.min_case].id;
    env_csv += csvField(channels[k]) + "," + shortest(e.max) + "," + mc + "," + shortest(e.t_max) + "," + shortest(e.min) +
               "," + nc + "," + shortest(e.t_min) + "\n";
    env_json += std::string(env_json.empty() ? "\n" : ",\n") + "    " + quote(channels[k]) + ": {\"max\": " +
                shortest(e.max) + ", \"max_case\": " + quote(mc) + ", \"t_max\": " + shortest(e.t_max) +
                ", \"min\": " + shortest(e.min) + ", \"min_case\": " + quote(nc) + ", \"t_min\": " + shortest(e.t_min) + "}";
  }
  std::vector<std::string> axes;
  for (const config::Axis& a : s.axes) axes.push_back(a.name);
  // Nothing of where the sweep file or its directory is: the same cases give the same bytes.
  const std::string pj = "{\n  \"axes\": " +
                         quotedList(axes) + ",\n  \"channels\": " + quotedList(channels) + ",\n  \"gears\": " +
                         quotedList(gears) + ",\n  \"done\": " + std::to_string(cases.size() - missing) +
                         ",\n  \"not_done\": " + std::to_string(missing) + ",\n  \"cases\": [" + cases_json +
                         "\n  ],\n  \"envelope\": {" + env_json + "\n  }\n}\n";
  const std::string dir = s.output + "/";
  writeFileAtomically(dir + "peaks.csv", {csv}, "the table of peaks");
  writeFileAtomically(dir + "envelope.csv", {env_csv}, "the envelope");
  writeFileAtomically(dir + "peaks.json", {pj}, "the table of peaks");
  return missing;
}

}  // namespace taxidyn::sweep
