// Only the rows a run writes are computed when no summary asks for every sample: the
// written rows must not depend on that, and the summary must still see every sample.
#include <gtest/gtest.h>

#include <cmath>

#include "support/run_helpers.hpp"

using namespace taxidyn;
using taxidyn::testing::MemorySink;

namespace {

struct Both {
  MemorySink plain;      // no summary: the output rows only are computed
  MemorySink summarized; // with a summary: every sample is
  std::vector<stream::ChannelStats> stats;
  int stride = 1;  // output rows every `stride` samples of the channels
};

Both runBoth(const std::vector<std::string>& sets) {
  std::vector<std::string> s{"motion.duration=3"};
  s.insert(s.end(), sets.begin(), sets.end());
  const config::RunConfig cfg = taxidyn::testing::referenceConfig(s);
  const run::Model model = run::buildModel(cfg);
  Both b;
  b.stride = cfg.analysis.output_stride;
  {
    run::Simulation sim(model);
    sim.run({&b.plain}, nullptr);
  }
  run::Simulation sim(model);
  stream::Summary summary(sim.channelNames(), sim.staticValues());
  sim.run({&b.summarized}, &summary);
  b.stats = summary.channels();
  return b;
}

class RowSelection : public ::testing::TestWithParam<std::vector<std::string>> {};

}  // namespace

TEST_P(RowSelection, WrittenRowsDoNotDependOnTheSummaryAndItSeesEverySample) {
  const Both b = runBoth(GetParam());
  ASSERT_EQ(b.plain.rows.size(), b.summarized.rows.size());
  ASSERT_GT(b.plain.rows.size(), 100u);
  // Bit for bit: the same arithmetic on every written row.
  for (size_t i = 0; i < b.plain.rows.size(); ++i) {
    for (size_t c = 0; c < b.plain.rows[i].size(); ++c) {
      ASSERT_EQ(b.plain.rows[i][c], b.summarized.rows[i][c]) << "row " << i << " column " << c;
    }
  }
  // The summary's extremes are taken at every sample: they bracket the written rows,
  // and the samples between rows reach beyond them in the lively channels (when every
  // sample is written, they are the written extremes).
  int beyond = 0;
  for (size_t c = 0; c < b.stats.size(); ++c) {
    double lo = 1e300, hi = -1e300;
    for (const auto& r : b.plain.rows) {
      lo = std::min(lo, r[c + 1]);
      hi = std::max(hi, r[c + 1]);
    }
    EXPECT_LE(b.stats[c].min, lo) << b.stats[c].name;
    EXPECT_GE(b.stats[c].max, hi) << b.stats[c].name;
    beyond += b.stats[c].max > hi || b.stats[c].min < lo;
  }
  if (b.stride > 1) {
    EXPECT_GE(beyond, static_cast<int>(b.stats.size()) / 2);
  } else {
    EXPECT_EQ(beyond, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Methods, RowSelection,
    ::testing::Values(std::vector<std::string>{},  // hybrid 8/14, dopri5, recurrence
                      std::vector<std::string>{"analysis.synth=fft"},
                      std::vector<std::string>{"analysis.synth=fft", "analysis.window=100"},
                      std::vector<std::string>{"analysis.fd_dt=0.0005"},
                      std::vector<std::string>{"analysis.fd_dt=0.001", "analysis.window=90"},
                      std::vector<std::string>{"analysis.method=time-history", "analysis.th_modes=14"},
                      std::vector<std::string>{"analysis.method=time-history", "analysis.integrator=rk4"},
                      std::vector<std::string>{"analysis.output_dt=0.00025"}));
