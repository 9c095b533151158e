// The hybrid stream end to end: invariance to the window, agreement of backends and
// methods, statics, checkpoints, and no allocation in the steady state.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "support/run_helpers.hpp"
#include "taxidyn/common/error.hpp"

using namespace taxidyn;
using taxidyn::testing::MemorySink;

namespace {

// Counts operator new while armed (the steady-state test below).
using taxidyn::testing::g_count;
using taxidyn::testing::g_news;

std::vector<std::string> hybrid(const std::vector<std::string>& more) {
  std::vector<std::string> s{"analysis.method=hybrid", "analysis.th_modes=8", "analysis.fd_modes=14"};
  s.insert(s.end(), more.begin(), more.end());
  return s;
}

MemorySink runSets(const std::vector<std::string>& sets) {
  return taxidyn::testing::runToMemory(taxidyn::testing::referenceConfig(sets));
}

// Largest difference over the channels (or the load channels only), each relative to its range in `a`.
double channelDiff(const MemorySink& a, const MemorySink& b, bool loads_only = false) {
  if (!loads_only) return taxidyn::testing::maxRelDiff(a, b);
  return taxidyn::testing::maxRelDiff(a, b, [](const std::string& n) {
    return n.find("_fore.") != std::string::npos || n.find("_aft.") != std::string::npos;
  });
}

class NullSink : public stream::Sink {
 public:
  void begin(const std::vector<std::string>&) override {}
  void write(const stream::Chunk& c, int) override { last = c.data(0, 0); }
  void finish() override {}
  void abandon() noexcept override {}
  stream::SinkPosition flushedPosition() override { return {}; }
  void resume(const std::vector<std::string>&, const stream::SinkPosition&) override {}
  double last = 0;
};

}  // namespace

TEST(Hybrid, WindowLengthDoesNotChangeOutput) {
  // Split: no mode of the reference dies out within 1024 samples, some within 40001
  // (ω ≥ 207 rad/s), so the windows compared here split the modes differently.
  for (const char* backend : {"recurrence", "fft", "split"}) {
    const std::string b = std::string("analysis.synth=") + backend;
    const MemorySink whole = runSets(hybrid({b, "analysis.window=40001"}));
    for (int w : {16, 1000, 4096}) {
      const double d = channelDiff(whole, runSets(hybrid({b, "analysis.window=" + std::to_string(w)})));
      EXPECT_LT(d, 1e-12) << backend << " window " << w;
    }
  }
}

TEST(Hybrid, FftAndRecurrenceBackendsAgreeOnTheReference) {
  const double d = channelDiff(runSets(hybrid({"analysis.synth=recurrence"})), runSets(hybrid({"analysis.synth=fft"})));
  std::printf("reference, 8/14: fft vs recurrence %.3e of range\n", d);
  EXPECT_LT(d, 1e-12);
}

TEST(Hybrid, FftAndRecurrenceBackendsAgreeOnA1200ModeBeam) {
  const std::vector<std::string> big{"structure.elements=600", "analysis.fd_modes=1202", "motion.duration=4.0",
                                     "analysis.window=1024"};
  auto with = [&](const char* b) {
    auto s = hybrid(big);
    s.push_back(std::string("analysis.synth=") + b);
    return s;
  };
  const MemorySink rec = runSets(with("recurrence"));
  const double d = channelDiff(rec, runSets(with("fft")), true);
  std::printf("600 elements, 8/1202: fft vs recurrence %.3e of range\n", d);
  EXPECT_LT(d, 1e-12);
  // Split: the slow modes by the recurrence, the ~1110 fast ones in transfer functions.
  const double ds = channelDiff(rec, runSets(with("split")), true);
  std::printf("600 elements, 8/1202: split vs recurrence %.3e of range\n", ds);
  EXPECT_LT(ds, 1e-12);
}

TEST(Hybrid, EqualsTheDirectTimeHistoryToDiscretizationErrorAtSecondOrder) {
  // th = fd = p: the only difference is the first-order hold of the strut forces in
  // the synthesis (O(dt²)) against RK4's O(dt⁴).
  std::vector<double> gaps;
  for (const char* dt : {"0.001", "0.0005", "0.00025"}) {
    const std::vector<std::string> common{"analysis.th_modes=8", "analysis.fd_modes=8", std::string("analysis.dt=") + dt,
                                          "motion.duration=6.0"};
    auto h = common, d = common;
    h.push_back("analysis.method=hybrid");
    d.push_back("analysis.method=time-history");
    gaps.push_back(channelDiff(runSets(d), runSets(h), true));
  }
  for (size_t k = 0; k + 1 < gaps.size(); ++k) {
    const double rate = std::log2(gaps[k] / gaps[k + 1]);
    std::printf("hybrid vs direct, 8 modes: gap %.3e -> %.3e of range, order %.3f\n", gaps[k], gaps[k + 1], rate);
    EXPECT_GT(rate, 1.8);
  }
  EXPECT_LT(gaps.back(), 1e-4);
}

TEST(Hybrid, FlatRunwayStaysStatic) {
  config::RunConfig cfg = taxidyn::testing::referenceConfig(hybrid({}));
  cfg.runway.clear();
  const run::Model model = run::buildModel(cfg);
  run::Simulation sim(model);
  MemorySink sink;
  sim.run({&sink}, nullptr);
  const double fs_static = sim.staticValues()[0];
  for (size_t c = 0; c < sim.channelNames().size(); ++c) {
    double dev = 0;
    for (const auto& r : sink.rows) dev = std::max(dev, std::abs(r[c + 1] - sim.staticValues()[c]));
    EXPECT_LT(dev, 1e-9 * fs_static) << sim.channelNames()[c];
  }
}

TEST(Hybrid, ContinuingFromACopiedStateIsBitIdentical) {
  for (const char* method : {"hybrid", "time-history", "iterative"}) {
    for (const char* b : {"recurrence", "fft", "split"}) {
      const config::RunConfig cfg = taxidyn::testing::referenceConfig(
          hybrid({std::string("analysis.method=") + method, std::string("analysis.synth=") + b, "analysis.window=1000"}));
      const run::Model model = run::buildModel(cfg);
      run::Simulation sim(model);
      MemorySink a, b2;
      run::SimulationState st = sim.initialState();
      for (int w = 0; w < 12; ++w) sim.advance(st, {&a}, nullptr);  // past the mat's start
      run::SimulationState copy = st;
      while (!sim.finished(st)) sim.advance(st, {&a}, nullptr);
      while (!sim.finished(copy)) sim.advance(copy, {&b2}, nullptr);
      const size_t n = b2.rows.size();
      ASSERT_GT(n, 1000u);
      for (size_t i = 0; i < n; ++i) ASSERT_EQ(a.rows[a.rows.size() - n + i], b2.rows[i]) << method << " " << b;
    }
  }
}

// Heap allocations after the first window of a run of cfg, into a null sink (and a CSV
// file's, with_csv) and a summary.
long steadyStateAllocations(const config::RunConfig& cfg, bool with_csv) {
  const run::Model model = run::buildModel(cfg);
  run::Simulation sim(model);
  NullSink sink;
  stream::CsvSink csv(::testing::TempDir() + "/taxidyn_noalloc.csv");
  stream::Summary summary(sim.channelNames(), sim.staticValues());
  std::vector<stream::Sink*> sinks{&sink};
  if (with_csv) {
    sinks.push_back(&csv);
    csv.begin(sim.channelNames());
  }
  run::SimulationState st = sim.initialState();
  sim.advance(st, sinks, &summary);
  g_news = 0;
  g_count = true;
  while (!sim.finished(st)) sim.advance(st, sinks, &summary);
  g_count = false;
  return g_news.load();
}

TEST(Hybrid, SteadyStateLoopDoesNotAllocate) {
  // The hybrid runs its decoupling estimate (a second time history) beside it.
  for (const char* method : {"hybrid", "time-history", "iterative"}) {
    for (const char* b : {"recurrence", "fft", "split"}) {
      const config::RunConfig cfg = taxidyn::testing::referenceConfig(
          hybrid({std::string("analysis.method=") + method, std::string("analysis.synth=") + b, "analysis.window=1024"}));
      EXPECT_EQ(steadyStateAllocations(cfg, true), 0) << method << " " << b;
    }
  }
  // The iterative hybrid with quasi-static higher modes and cheap early passes (the
  // reference refined to 600 elements: 160 modes, 51 of them above 2000 Hz).
  EXPECT_EQ(steadyStateAllocations(taxidyn::testing::referenceConfig({"analysis.method=iterative",
                                                                      "structure.elements=600",
                                                                      "analysis.fd_modes=160", "motion.duration=3.0"}),
                                   false),
            0)
      << "iterative, 160 modes";
}

TEST(Hybrid, CoarserSynthesisStepIsWindowInvariantAndSecondOrder) {
  // The source's setting: forces sampled every k-th step, first-order hold between.
  const MemorySink fine = runSets(hybrid({"motion.duration=6.0"}));
  std::vector<double> err;
  for (const char* fd : {"0.002", "0.001", "0.0005"}) {
    const std::string key = std::string("analysis.fd_dt=") + fd;
    const MemorySink whole = runSets(hybrid({key, "motion.duration=6.0", "analysis.window=24001"}));
    for (const char* w : {"16", "1000"}) {
      EXPECT_LT(channelDiff(whole, runSets(hybrid({key, "motion.duration=6.0", std::string("analysis.window=") + w}))),
                1e-12)
          << fd << " window " << w;
    }
    err.push_back(channelDiff(fine, whole, true));
  }
  for (size_t k = 0; k + 1 < err.size(); ++k) {
    const double rate = std::log2(err[k] / err[k + 1]);
    std::printf("fd_dt halved: load error %.3e -> %.3e of range, order %.3f\n", err[k], err[k + 1], rate);
    EXPECT_GT(rate, 1.8);
  }
}

TEST(Hybrid, ResponseBeyondTheSanityBoundStopsBeforeItIsWritten) {
  config::RunConfig cfg = taxidyn::testing::referenceConfig(hybrid({"analysis.window=256"}));
  cfg.analysis.response_bound = 1.25e6;  // the moment at coordinate 4 peaks near 1.3e6 (lbf·in) at 5.15 s
  const run::Model model = run::buildModel(cfg);
  run::Simulation sim(model);
  MemorySink sink;
  try {
    sim.run({&sink}, nullptr);
    FAIL() << "no fault";
  } catch (const taxidyn::NumericalError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("channel M4_aft."), std::string::npos) << what;
    EXPECT_EQ(what.find("gear '"), std::string::npos) << what;  // a cut, not a gear
    EXPECT_NE(what.find("sanity bound"), std::string::npos) << what;
    EXPECT_GT(e.time(), 4.0);  // where the moment peaks, not before
  }
  // Whole windows only (256 samples = 32 output rows), none past the bound.
  EXPECT_EQ(sink.rows.size() % 32, 0u);
  for (const auto& r : sink.rows) {
    for (size_t c = 1; c < r.size(); ++c) EXPECT_LE(std::abs(r[c]), 1.25e6);
  }
}

TEST(Hybrid, WindowDefaultsByBackendAndAnExplicitOneIsKept) {
  // Short windows for the recurrence and the direct method (cache), long ones for the
  // FFT path (transform cost per sample); the output does not depend on it (above).
  const auto window = [](const std::vector<std::string>& sets) {
    const run::Model model = run::buildModel(taxidyn::testing::referenceConfig(sets));
    const run::Simulation sim(model);
    return std::make_pair(sim.window(), sim.synthBackend());
  };
  EXPECT_EQ(window({}), std::make_pair(128, synth::Backend::Recurrence));
  EXPECT_EQ(window({"analysis.synth=fft"}), std::make_pair(1024, synth::Backend::Fft));
  EXPECT_EQ(window({"analysis.synth=fft", "analysis.window=300"}).first, 300);
  EXPECT_EQ(window({"analysis.synth=split"}), std::make_pair(1024, synth::Backend::Split));
  // Auto on a fine model: ~1110 of its 1202 modes die out within 1024 samples, so the
  // split path is the cheapest (its transforms cost less than stepping them).
  EXPECT_EQ(window({"structure.elements=600", "analysis.fd_modes=1202"}), std::make_pair(1024, synth::Backend::Split));
  EXPECT_EQ(window({"analysis.method=time-history"}).first, 128);
}

TEST(Hybrid, DefaultToleranceKeepsTheIntegratorWellBelowTheHoldError) {
  // The hybrid's default dopri5 tolerance (1e-7, looser than the direct method's 1e-8)
  // is justified only if its integration error stays small beside the error the
  // synthesis makes anyway, its first-order hold: O(dt²), estimated by Richardson from
  // dt and dt/2. The integration error: the default against a tolerance of 1e-11.
  const auto tolerance = [](const std::vector<std::string>& sets) {
    const run::Model model = run::buildModel(taxidyn::testing::referenceConfig(sets));
    return run::Simulation(model).tolerance();
  };
  EXPECT_EQ(tolerance({}), 1e-7);
  EXPECT_EQ(tolerance({"analysis.method=time-history"}), 1e-8);
  EXPECT_EQ(tolerance({"analysis.tolerance=3e-9"}), 3e-9);
  EXPECT_EQ(tolerance({"analysis.method=time-history", "analysis.tolerance=3e-6"}), 3e-6);

  const MemorySink def = runSets(hybrid({}));
  const MemorySink tight = runSets(hybrid({"analysis.tolerance=1e-11"}));
  const MemorySink half = runSets(hybrid({"analysis.dt=0.000125", "analysis.tolerance=1e-11"}));
  const double integration = channelDiff(tight, def);
  const double hold = channelDiff(tight, half) * 4.0 / 3.0;  // error of the dt run, Richardson
  std::printf("hybrid 8/14, default tolerance: integration error %.3e, hold error %.3e of range (ratio %.3f)\n",
              integration, hold, integration / hold);
  EXPECT_LT(integration, 0.1 * hold);
  EXPECT_GT(hold, 1e-6);  // the hold error is what it is at this dt (6e-6 of range)
}
