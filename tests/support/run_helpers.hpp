#pragma once
// Shared test helpers: the reference config and an in-memory sink.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "taxidyn/config/config.hpp"
#include "taxidyn/run/simulation.hpp"
#include "taxidyn/stream/sink.hpp"

namespace taxidyn::testing {

inline std::string referenceConfigPath() {
  std::string p = TAXIDYN_SOURCE_DIR;  // not string + literal: see cli_helpers.hpp
  return p += "/configs/reference-beam-am2.toml";
}

inline config::RunConfig referenceConfig(const std::vector<std::string>& sets = {}) {
  return config::loadConfig(referenceConfigPath(), sets);
}

// Keeps every written row: rows[i] = {time, channels...}.
class MemorySink : public stream::Sink {
 public:
  void begin(const std::vector<std::string>& names) override { names_ = names; }
  void write(const stream::Chunk& chunk, int stride) override {
    for (int i = 0; i < chunk.rows; ++i) {
      if ((chunk.first_step + i) % stride != 0) continue;
      std::vector<double> r{chunk.time(i)};
      for (int c = 0; c < chunk.columns(); ++c) r.push_back(chunk.data(i, c));
      rows.push_back(std::move(r));
    }
  }
  void finish() override {}
  void abandon() noexcept override {}
  stream::SinkPosition flushedPosition() override { return {static_cast<long>(rows.size()), 0}; }
  void resume(const std::vector<std::string>& names, const stream::SinkPosition&) override { names_ = names; }
  int column(const std::string& name) const {
    for (size_t c = 0; c < names_.size(); ++c) {
      if (names_[c] == name) return static_cast<int>(c) + 1;
    }
    return -1;
  }
  std::vector<std::vector<double>> rows;
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_;
};

// A channel's static value by name (a test failure and NaN if there is none).
inline double staticChannel(const run::Simulation& sim, const std::string& name) {
  for (size_t c = 0; c < sim.channelNames().size(); ++c) {
    if (sim.channelNames()[c] == name) return sim.staticValues()[c];
  }
  ADD_FAILURE() << "no channel " << name;
  return NAN;
}

// Runs a config to the end and keeps the output rows.
// Largest difference of the channels of `b` from the same-named channels of `a`, each
// relative to its range in `a`: only the channels `keep` accepts (every one without it);
// names of `a` that `b` lacks are skipped. `worst`, if given, gets the channel's name.
inline double maxRelDiff(const MemorySink& a, const MemorySink& b,
                         const std::function<bool(const std::string&)>& keep = {}, std::string* worst = nullptr) {
  EXPECT_EQ(a.rows.size(), b.rows.size());
  double most = 0;
  for (size_t c = 0; c < a.names().size(); ++c) {
    const int cb = b.column(a.names()[c]);
    if (cb < 0 || (keep && !keep(a.names()[c]))) continue;
    double lo = 1e300, hi = -1e300, d = 0;
    for (size_t i = 0; i < a.rows.size() && i < b.rows.size(); ++i) {
      lo = std::min(lo, a.rows[i][c + 1]);
      hi = std::max(hi, a.rows[i][c + 1]);
      d = std::max(d, std::abs(a.rows[i][c + 1] - b.rows[i][cb]));
    }
    const double rel = d / std::max(hi - lo, 1e-300);
    if (rel > most) {
      most = rel;
      if (worst) *worst = a.names()[c];
    }
  }
  return most;
}

inline MemorySink runToMemory(const config::RunConfig& cfg) {
  const run::Model model = run::buildModel(cfg);
  run::Simulation sim(model);
  MemorySink sink;
  sim.run({&sink}, nullptr);
  return sink;
}

}  // namespace taxidyn::testing
