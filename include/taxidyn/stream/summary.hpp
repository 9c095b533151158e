#pragma once
// Run summary: per channel the extremes (taken at every step, not from the
// decimated output) with their times, and the static value.
#include <string>
#include <vector>

#include "taxidyn/stream/chunk.hpp"

namespace taxidyn::stream {

struct ChannelStats {
  std::string name;
  double static_value = 0.0;  // value in the static equilibrium
  double min = 0.0, max = 0.0;
  double t_min = 0.0, t_max = 0.0;  // times of the extremes [time]
};

class Summary {
 public:
  Summary(const std::vector<std::string>& names, const std::vector<double>& static_values);
  void update(const Chunk& chunk);
  const std::vector<ChannelStats>& channels() const { return ch_; }
  long samples() const { return samples_; }
  // Continues from a checkpoint's extremes (same channels, in order).
  void restore(const std::vector<ChannelStats>& channels, long samples) {
    for (size_t c = 0; c < ch_.size() && c < channels.size(); ++c) {
      const std::string name = ch_[c].name;
      ch_[c] = channels[c];
      ch_[c].name = name;
    }
    samples_ = samples;
  }
  // JSON object of the channels plus `facts` (already JSON members, "k": v, ...).
  std::string json(const std::string& facts) const;

 private:
  std::vector<ChannelStats> ch_;
  long samples_ = 0;
};

// Peak resident set size of this process [bytes].
long peakRssBytes();

}  // namespace taxidyn::stream
