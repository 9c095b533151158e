#include "taxidyn/stream/summary.hpp"

#include <sys/resource.h>

#include "taxidyn/common/format.hpp"

namespace taxidyn::stream {

Summary::Summary(const std::vector<std::string>& names, const std::vector<double>& static_values) {
  for (size_t c = 0; c < names.size(); ++c) {
    ChannelStats s;
    s.name = names[c];
    s.static_value = static_values[c];
    ch_.push_back(s);
  }
}

void Summary::update(const Chunk& chunk) {
  for (int i = 0; i < chunk.rows; ++i) {
    const double t = chunk.time(i);
    const bool first = samples_ == 0;
    for (size_t c = 0; c < ch_.size(); ++c) {
      const double v = chunk.data(i, static_cast<int>(c));
      ChannelStats& s = ch_[c];
      if (first || v < s.min) { s.min = v; s.t_min = t; }
      if (first || v > s.max) { s.max = v; s.t_max = t; }
    }
    ++samples_;
  }
}

void Summary::countEvent(std::string_view gear, std::string_view kind) {
  for (EventCount& e : events_) {
    if (e.gear == gear && e.kind == kind) {
      ++e.count;
      return;
    }
  }
  events_.push_back({std::string(gear), std::string(kind), 1});
}

namespace {
void jsonString(std::string& out, const std::string& s) {
  out += '"';
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  out += '"';
}
void jsonNumber(std::string& out, double v) { appendShortest(out, v); }
}  // namespace

std::string Summary::json(const std::string& facts) const {
  std::string out = "{\n";
  if (!facts.empty()) out += facts + ",\n";
  out += "  \"samples\": " + std::to_string(samples_) + ",\n  \"events\": {";
  for (size_t k = 0; k < events_.size(); ++k) {
    out += k == 0 ? "\n    " : ",\n    ";
    jsonString(out, events_[k].gear + "." + events_[k].kind);
    out += ": " + std::to_string(events_[k].count);
  }
  out += events_.empty() ? "},\n" : "\n  },\n";
  out += "  \"channels\": {\n";
  for (size_t c = 0; c < ch_.size(); ++c) {
    const ChannelStats& s = ch_[c];
    out += "    ";
    jsonString(out, s.name);
    out += ": {\"static\": ";
    jsonNumber(out, s.static_value);
    out += ", \"min\": ";
    jsonNumber(out, s.min);
    out += ", \"t_min\": ";
    jsonNumber(out, s.t_min);
    out += ", \"max\": ";
    jsonNumber(out, s.max);
    out += ", \"t_max\": ";
    jsonNumber(out, s.t_max);
    out += c + 1 < ch_.size() ? "},\n" : "}\n";
  }
  out += "  }\n}\n";
  return out;
}

long peakRssBytes() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss * 1024L;  // Linux reports kilobytes
}

}  // namespace taxidyn::stream
