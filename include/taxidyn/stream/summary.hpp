#pragma once
// Run summary: per channel the extremes (taken at every step, not from the
// decimated output) with their times, and the static value.
#include <string>
#include <string_view>
#include <vector>

#include "taxidyn/stream/chunk.hpp"

namespace taxidyn::stream {

struct ChannelStats {
  std::string name;
  double static_value = 0.0;  // value in the static equilibrium
  double min = 0.0, max = 0.0;
  double t_min = 0.0, t_max = 0.0;  // times of the extremes [time]
};

// How many events of one kind a gear had (key "<gear>.<kind>" in the JSON).
struct EventCount {
  std::string gear;
  std::string kind;  // timehist::eventKindName
  long count = 0;
};

class Summary {
 public:
  Summary(const std::vector<std::string>& names, const std::vector<double>& static_values);
  void update(const Chunk& chunk);
  const std::vector<ChannelStats>& channels() const { return ch_; }
  long samples() const { return samples_; }
  // Counts one event; allocates only on the first event of a (gear, kind) pair.
  void countEvent(std::string_view gear, std::string_view kind);
  // In the order of each pair's first event.
  const std::vector<EventCount>& events() const { return events_; }
  // Continues from a checkpoint's extremes (same channels, in order) and event counts.
  void restore(const std::vector<ChannelStats>& channels, long samples,
               const std::vector<EventCount>& events = {}) {
    for (size_t c = 0; c < ch_.size() && c < channels.size(); ++c) {
      const std::string name = ch_[c].name;
      ch_[c] = channels[c];
      ch_[c].name = name;
    }
    samples_ = samples;
    events_ = events;
  }
  // JSON object of the channels plus `facts` (already JSON members, "k": v, ...).
  std::string json(const std::string& facts) const;

 private:
  std::vector<ChannelStats> ch_;
  long samples_ = 0;
  std::vector<EventCount> events_;
};

// Peak resident set size of this process [bytes].
long peakRssBytes();

}  // namespace taxidyn::stream
