// The iterative hybrid (issue 15): the time history sees the higher modes' motion at the
// gear attachments, per window until the strut forces agree. Against the direct time
// history with every mode, in dt and in the tolerance; against the plain hybrid where
// there is nothing to correct; invariance to the window; the plain hybrid's decoupling
// estimate against its measured error; nonconvergence.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/config_error.hpp"
#include "support/run_helpers.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"

using namespace taxidyn;
using taxidyn::testing::MemorySink;

namespace {

// A run of the reference with `sets`, and its counters.
struct Result {
  MemorySink out;
  run::RunStats stats;
  std::vector<double> statics;
};

Result runSets(const std::vector<std::string>& sets) {
  const run::Model model = run::buildModel(taxidyn::testing::referenceConfig(sets));
  run::Simulation sim(model);
  Result r;
  r.stats = sim.run({&r.out}, nullptr);
  r.statics = sim.staticValues();
  return r;
}

std::vector<std::string> with(std::vector<std::string> base, const std::vector<std::string>& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

// Largest |a − b| of one channel over the rows.
double maxAbsDiff(const MemorySink& a, const MemorySink& b, const std::string& name) {
  const size_t c = static_cast<size_t>(std::find(a.names().begin(), a.names().end(), name) - a.names().begin()) + 1;
  EXPECT_LT(c, a.rows[0].size()) << name;
  double d = 0;
  for (size_t i = 0; i < a.rows.size(); ++i) d = std::max(d, std::abs(a.rows[i][c] - b.rows[i][c]));
  return d;
}

// Largest |a − b| of a gear's strut force over its static value in a (the iteration's measure).
double strutForceDiff(const Result& a, const Result& b, const std::string& gear) {
  const std::string name = gear + ".strut_force";
  const size_t c =
      static_cast<size_t>(std::find(a.out.names().begin(), a.out.names().end(), name) - a.out.names().begin());
  return maxAbsDiff(a.out, b.out, name) / std::abs(a.statics[c]);
}

const std::vector<std::string> kDirect14{"analysis.method=time-history", "analysis.th_modes=14"};
const std::vector<std::string> kIterative{"analysis.method=iterative", "analysis.th_modes=8", "analysis.fd_modes=14"};

}  // namespace

TEST(Iterative, EightOfFourteenIsTheDirectFourteenToTheHoldsSecondOrderError) {
  // The plain hybrid 8/14 misses direct-14 by 3.92 % of range (its decoupling); the
  // iterative one by the first-order hold's O(dt²) only. 6 s covers the mat.
  std::vector<double> err;
  for (const char* dt : {"0.00025", "0.000125"}) {
    const std::vector<std::string> common{std::string("analysis.dt=") + dt, "motion.duration=6.0"};
    const Result d = runSets(with(kDirect14, common));
    const Result it = runSets(with(kIterative, common));
    std::string worst;
    err.push_back(maxRelDiff(d.out, it.out, {}, &worst));
    std::printf("iterative 8/14 vs direct-14, dt = %s: %.3e of range (%s); passes per window %.3f (most %ld)\n", dt,
                err.back(), worst.c_str(), static_cast<double>(it.stats.iterations) / it.stats.windows,
                it.stats.most_iterations);
    EXPECT_EQ(it.stats.unconverged, 0);
  }
  EXPECT_LT(err[0], 2e-5) << "every channel within 2e-5 of range at dt = 0.00025";
  const double rate = std::log2(err[0] / err[1]);
  std::printf("order in dt: %.3f\n", rate);
  EXPECT_GT(rate, 1.8);
}

TEST(Iterative, ItsErrorFallsWithTheIterationToleranceToTheHolds) {
  // With a held first pass: a causal one (the default) is already within ~1e-5 of range
  // of the fixed point, so that even 1e-2 leaves only the hold (see the causal test).
  const std::vector<std::string> common{"motion.duration=6.0"};
  const Result d = runSets(with(kDirect14, common));
  std::vector<double> err;
  std::vector<double> passes;
  for (const char* tol : {"1e-2", "1e-4", "1e-7"}) {
    const Result it = runSets(with(kIterative, with(common, {std::string("analysis.iteration_tolerance=") + tol,
                                                             "analysis.causal_first_pass=false"})));
    err.push_back(maxRelDiff(d.out, it.out));
    passes.push_back(static_cast<double>(it.stats.iterations) / it.stats.windows);
    std::printf("iteration tolerance %s: %.3e of range from direct-14, %.3f passes per window\n", tol, err.back(),
                passes.back());
  }
  // Loose, the correction is cut short; tight, what is left is the hold (dt = 0.00025: ~6e-6).
  EXPECT_GT(err[0], 3.0 * err[2]);
  EXPECT_LT(err[1], err[0]);
  EXPECT_LT(err[2], 2e-5);
  EXPECT_LT(passes[0], passes[2]);
}

TEST(Iterative, FourteenOfFourteenIsThePlainHybridInOnePass) {
  // Nothing beyond the time history's modes: nothing to correct. The same tolerance for both.
  const std::vector<std::string> common{"analysis.th_modes=14", "analysis.fd_modes=14", "analysis.tolerance=1e-8",
                                        "motion.duration=6.0"};
  const Result plain = runSets(with(common, {"analysis.method=hybrid"}));
  const Result it = runSets(with(common, {"analysis.method=iterative"}));
  const double d = maxRelDiff(plain.out, it.out);
  std::printf("iterative 14/14 vs plain 14/14: %.3e of range, %ld passes in %ld windows\n", d, it.stats.iterations,
              it.stats.windows);
  EXPECT_LT(d, 1e-12);
  EXPECT_EQ(it.stats.iterations, it.stats.windows);
  EXPECT_GT(it.stats.windows, 0);
}

TEST(Iterative, WindowLengthChangesNothingBeyondTheIterationTolerance) {
  // The window's start state is exact, so the window only decides where the passes stop:
  // the strut forces agree to the tolerance (relative to the static strut force). Two
  // windows: the synthesis's (analysis.window) and the iteration's (iteration_window, at
  // most the other; default 24), which the passes converge in one by one. The adaptive
  // integrator's steps end with each iteration window: its tolerance tightened to keep
  // its own share below that.
  const double tol = 1e-7;
  const std::vector<std::string> common{"motion.duration=6.0", "analysis.tolerance=1e-11",
                                        "analysis.iteration_tolerance=1e-7"};
  const Result ref = runSets(with(kIterative, with(common, {"analysis.window=128"})));
  const std::vector<std::vector<std::string>> cases{{"analysis.window=16"},
                                                    {"analysis.window=1024"},
                                                    {"analysis.window=4096", "analysis.iteration_window=16"},
                                                    {"analysis.window=4096", "analysis.iteration_window=1024"},
                                                    {"analysis.window=4096", "analysis.iteration_window=4096"}};
  for (const std::vector<std::string>& w : cases) {
    const std::string what = w.size() == 1 ? w[0] : w[0] + ", " + w[1];
    const Result r = runSets(with(kIterative, with(common, w)));
    for (const char* g : {"nose", "main"}) {
      const std::string name = std::string(g) + ".strut_force";
      const double rel = strutForceDiff(ref, r, g);
      std::printf("%s vs window 128: %s %.3e of its static strut force (tolerance %.0e); %.3f passes per "
                  "iteration window\n", what.c_str(), name.c_str(), rel, tol,
                  static_cast<double>(r.stats.iterations) / r.stats.windows);
      EXPECT_LT(rel, 3.0 * tol) << name << " " << what;
    }
    EXPECT_LT(maxRelDiff(ref.out, r.out), 1e-6) << "every channel, " << what;
  }
}

TEST(Iterative, AndersonsMixOfThePassesConvergesToTheSameAnswerInFewerPasses) {
  // analysis.anderson_depth (default 5): each pass's input mixed from the last ones
  // (common::Anderson) instead of the last pass's strut forces alone. The same fixed
  // point: the strut forces within the tolerance of the plain iteration's. From a held
  // first pass: after a causal one (the default) the passes left are too few for the mix
  // to save one (the reference: 2.31 passes a window either way).
  const double tol = 1e-7;
  const std::vector<std::string> common{"analysis.tolerance=1e-11", "analysis.iteration_tolerance=1e-7",
                                        "analysis.causal_first_pass=false"};
  const Result plain = runSets(with(kIterative, with(common, {"analysis.anderson_depth=0"})));
  const Result mixed = runSets(with(kIterative, common));
  for (const char* g : {"nose", "main"}) {
    const std::string name = std::string(g) + ".strut_force";
    const double rel = strutForceDiff(plain, mixed, g);
    std::printf("Anderson against the plain passes: %s %.3e of its static strut force\n", name.c_str(), rel);
    EXPECT_LT(rel, 3.0 * tol) << name;
  }
  std::printf("passes: plain %ld (%.3f a window, most %ld), Anderson %ld (%.3f, most %ld)\n", plain.stats.iterations,
              static_cast<double>(plain.stats.iterations) / plain.stats.windows, plain.stats.most_iterations,
              mixed.stats.iterations, static_cast<double>(mixed.stats.iterations) / mixed.stats.windows,
              mixed.stats.most_iterations);
  EXPECT_EQ(plain.stats.windows, mixed.stats.windows);
  EXPECT_LT(mixed.stats.iterations, plain.stats.iterations);
  EXPECT_EQ(mixed.stats.unconverged, 0);
}

TEST(Iterative, QuasiStaticHigherModesConvergeToTheExactOnesAsTheCutoffRises) {
  // analysis.quasi_static_above (default and least: the sample grid's Nyquist frequency,
  // 2000 Hz at dt = 0.00025): the higher modes above it enter the coupling by their static
  // flexibility (synth::HigherModes). The reference refined to 600 elements with 160
  // modes (8 in the time history; modes 110 … 160 at 2.0 … 4.3 kHz), tight tolerances,
  // over the nose gear's ramp onto the mat: the error is below the iteration's default
  // tolerance and smaller with fewer modes left to the approximation (measured 3.1e-7,
  // 1.7e-7, 5.0e-8 of the static strut force with 51, 26, 6 of them); none above the
  // cutoff is the exact coupling, bit for bit. The reference itself has no mode above
  // 2000 Hz.
  const std::vector<std::string> fine{"analysis.method=iterative", "structure.elements=600", "analysis.fd_modes=160",
                                      "motion.duration=2.8", "analysis.iteration_tolerance=1e-10",
                                      "analysis.tolerance=1e-11"};
  const Result exact = runSets(with(fine, {"analysis.quasi_static_above=1e9"}));
  const Result none = runSets(with(fine, {"analysis.quasi_static_above=5000"}));
  EXPECT_EQ(maxRelDiff(exact.out, none.out), 0.0);
  // The strut forces' difference, of their static values (the iteration's measure).
  auto strutDiff = [&](const Result& r) {
    return std::max(strutForceDiff(exact, r, "nose"), strutForceDiff(exact, r, "main"));
  };
  std::vector<double> err;
  for (const char* hz : {"2000", "3000", "4000"}) {  // 51, 26, 6 modes quasi-static
    const Result r = runSets(with(fine, {std::string("analysis.quasi_static_above=") + hz}));
    err.push_back(strutDiff(r));
    std::printf("quasi-static above %s Hz: strut forces %.3e of static from the exact coupling; every channel %.3e "
                "of range\n", hz, err.back(), maxRelDiff(exact.out, r.out));
    EXPECT_EQ(r.stats.unconverged, 0);
    EXPECT_GT(err.back(), 0.0);
    // Below half the iteration's own default tolerance (1e-6 of static).
    EXPECT_LT(err.back(), 5e-7) << hz;
  }
  EXPECT_GT(err[0], err[1]);
  EXPECT_GT(err[1], err[2]);
  // Below the Nyquist frequency: refused.
  const auto e = taxidyn::testing::configErrorOf(
      [] { taxidyn::testing::referenceConfig(with(kIterative, {"analysis.quasi_static_above=1999"})); });
  EXPECT_EQ(e.key(), "analysis.quasi_static_above");
  EXPECT_NE(e.detail().find("Nyquist"), std::string::npos) << e.detail();
}

TEST(Iterative, CheapEarlyPassesReachTheExactPassesFixedPoint) {
  // With many exact higher modes (here 52: the reference refined to 600 elements, 60
  // modes), the early passes see them through the cubic Hermite interpolant of their
  // exact sample states (analysis.cheap_passes, default true), the last ones exactly: a
  // window ends on an exact pass within the tolerance, so the answer is the exact
  // passes' to the tolerance (of the static strut force).
  const double tol = 1e-7;
  const std::vector<std::string> fine{"analysis.method=iterative", "structure.elements=600", "analysis.fd_modes=60",
                                      "motion.duration=3.0", "analysis.tolerance=1e-11",
                                      "analysis.iteration_tolerance=1e-7"};
  const Result exact = runSets(with(fine, {"analysis.cheap_passes=false"}));
  const Result cheap = runSets(fine);
  for (const char* g : {"nose", "main"}) {
    const std::string name = std::string(g) + ".strut_force";
    const double rel = strutForceDiff(exact, cheap, g);
    std::printf("cheap early passes against exact ones: %s %.3e of its static strut force\n", name.c_str(), rel);
    EXPECT_LT(rel, 3.0 * tol) << name;
    EXPECT_GT(rel, 0.0) << name << ": the cheap passes ran";
  }
  std::printf("passes: exact %ld (%.3f a window), cheap early %ld (%.3f)\n", exact.stats.iterations,
              static_cast<double>(exact.stats.iterations) / exact.stats.windows, cheap.stats.iterations,
              static_cast<double>(cheap.stats.iterations) / cheap.stats.windows);
  EXPECT_EQ(cheap.stats.unconverged, 0);
  // And the run continues from a copied state bit for bit (the state carries the last
  // window's pass count, which decides the next first pass).
  const run::Model model = run::buildModel(taxidyn::testing::referenceConfig(fine));
  run::Simulation sim(model);
  MemorySink a, b;
  run::SimulationState st = sim.initialState();
  while (st.th.step < 9720) sim.advance(st, {&a}, nullptr);  // 2.43 s: the nose on the ramp
  run::SimulationState copy = st;
  while (!sim.finished(st)) sim.advance(st, {&a}, nullptr);
  while (!sim.finished(copy)) sim.advance(copy, {&b}, nullptr);
  const size_t n = b.rows.size();
  ASSERT_GT(n, 100u);
  for (size_t i = 0; i < n; ++i) ASSERT_EQ(a.rows[a.rows.size() - n + i], b.rows[i]) << i;
}

TEST(Iterative, ALooserFirstPassReachesTheSameFixedPointInFewerEvaluations) {
  // Each window's first pass (after one of more than one pass) only leads the input
  // towards the fixed point: at 100 × the tolerance (analysis.first_pass_tolerance's
  // default) its steps are longer, and the answer is the full-tolerance first pass's to
  // the iteration's tolerance (the integrator's error held far below it here).
  const double tol = 1e-7;
  const std::vector<std::string> tight{"analysis.method=iterative", "analysis.tolerance=1e-11",
                                       "analysis.iteration_tolerance=1e-7"};
  const Result full = runSets(with(tight, {"analysis.first_pass_tolerance=1e-11"}));
  const Result loose = runSets(tight);
  for (const char* g : {"nose", "main"}) {
    const double rel = strutForceDiff(full, loose, g);
    std::printf("first pass at 100 x the tolerance against at it: %s strut force %.3e of static\n", g, rel);
    EXPECT_LT(rel, 3.0 * tol) << g;
    EXPECT_GT(rel, 0.0) << g << ": the looser first passes ran";
  }
  std::printf("right-hand sides: %ld at the tolerance, %ld looser first; passes %.3f and %.3f a window\n",
              full.stats.rhs_evaluations, loose.stats.rhs_evaluations,
              static_cast<double>(full.stats.iterations) / full.stats.windows,
              static_cast<double>(loose.stats.iterations) / loose.stats.windows);
  EXPECT_LT(loose.stats.rhs_evaluations, full.stats.rhs_evaluations);
  EXPECT_EQ(loose.stats.unconverged, 0);
  // At least the tolerance in use, below 1e-2, and only with the iterative method.
  for (const char* bad : {"analysis.first_pass_tolerance=1e-12", "analysis.first_pass_tolerance=0.02"}) {
    const auto e = taxidyn::testing::configErrorOf([&] { run::buildModel(taxidyn::testing::referenceConfig(with(tight, {bad}))); });
    EXPECT_EQ(e.key(), "analysis.first_pass_tolerance") << bad;
  }
  const auto h = taxidyn::testing::configErrorOf(
      [] { taxidyn::testing::referenceConfig({"analysis.first_pass_tolerance=1e-6"}); });
  EXPECT_EQ(h.key(), "analysis.first_pass_tolerance");
  EXPECT_NE(h.detail().find("only with method = \"iterative\""), std::string::npos) << h.detail();
}

TEST(Iterative, TheHybridsDecouplingEstimateIsItsMeasuredErrorWithinAFactorThree) {
  // The first correction of the strut forces, run beside the plain hybrid, against the
  // plain hybrid's difference from direct-14 (on the output rows).
  const Result d = runSets(kDirect14);
  for (const char* th : {"8", "4"}) {
    const Result h = runSets({"analysis.method=hybrid", std::string("analysis.th_modes=") + th, "analysis.fd_modes=14"});
    ASSERT_EQ(h.stats.decoupling.size(), 2u);
    ASSERT_LT(h.stats.decoupling_failed_at, 0.0);
    const char* gears[] = {"nose", "main"};
    for (int g = 0; g < 2; ++g) {
      const double measured = maxAbsDiff(d.out, h.out, std::string(gears[g]) + ".strut_force");
      const double ratio = h.stats.decoupling[g] / measured;
      std::printf("hybrid %s/14, %s: decoupling estimate %.6g lbf, measured %.6g lbf, ratio %.3f\n", th, gears[g],
                  h.stats.decoupling[g], measured, ratio);
      EXPECT_GT(ratio, 1.0 / 3.0) << th << " " << gears[g];
      EXPECT_LT(ratio, 3.0) << th << " " << gears[g];
    }
  }
}

TEST(Iterative, PassesAfterTheSecondTakeItsStepsAndConvergeInNoMorePasses) {
  // Passes 3… replay pass 2's steps (timehist::TimeHistory::replaySteps), so that they
  // differ by their input only. The reference (10 s, iteration window 128, as it was
  // measured with before the default became 32) with each pass taking
  // its own adaptive steps took 1098 passes in 313 windows (3.508, 6 at most) at the
  // default iteration_tolerance 1e-6, and 1707 (5.454, 8 at most) at 1e-9: no more now.
  // The replayed passes reject no trial step: the rejections do not grow with the
  // passes (with adaptive passes: 1588 and 2466).
  struct Before {
    const char* tol;
    long passes, most;
  };
  long rejected[2], k = 0;
  for (const Before b : {Before{"1e-6", 1098, 6}, Before{"1e-9", 1707, 8}}) {
    const Result r = runSets(
        with(kIterative, {std::string("analysis.iteration_tolerance=") + b.tol, "analysis.iteration_window=128"}));
    std::printf("iteration tolerance %s: %ld passes in %ld windows (%.3f, most %ld; before %ld, most %ld); "
                "%ld accepted, %ld rejected steps\n",
                b.tol, r.stats.iterations, r.stats.windows, static_cast<double>(r.stats.iterations) / r.stats.windows,
                r.stats.most_iterations, b.passes, b.most, r.stats.accepted_steps, r.stats.rejected_steps);
    EXPECT_EQ(r.stats.windows, 313);
    EXPECT_EQ(r.stats.unconverged, 0);
    EXPECT_LE(r.stats.iterations, b.passes) << b.tol;
    EXPECT_LE(r.stats.most_iterations, b.most) << b.tol;
    rejected[k++] = r.stats.rejected_steps;
  }
  EXPECT_LE(rejected[1], rejected[0] + 10) << "609 more passes, no more rejections";
}

TEST(Iterative, TheEstimateOnThePlainTimeHistorysStepsIsTheAdaptiveOnes) {
  // The decoupling estimate's shadow replays the plain time history's steps of each
  // window (cut at the window's end) instead of choosing its own. With steps of its own
  // it was 145.90768597924762 and 333.34543599355675 lbf on the reference (8/14, 10 s);
  // on the replayed steps it is within 1e-6 of that (measured: 3.6e-9 and 1.4e-8).
  const Result h = runSets({});
  ASSERT_EQ(h.stats.decoupling.size(), 2u);
  ASSERT_LT(h.stats.decoupling_failed_at, 0.0);
  const double adaptive[] = {145.90768597924762, 333.34543599355675};
  for (int g = 0; g < 2; ++g) {
    const double rel = std::abs(h.stats.decoupling[g] / adaptive[g] - 1.0);
    std::printf("gear %d: estimate %.17g lbf on the replayed steps, %.17g on its own: %.3e apart\n", g,
                h.stats.decoupling[g], adaptive[g], rel);
    EXPECT_LT(rel, 1e-6);
  }
}

TEST(Iterative, AWindowThatDoesNotConvergeStopsTheRunNamingItsTime) {
  // One pass cannot show convergence once the strut forces change (the nose gear on the
  // mat's ramp, t ≈ 2.4 s); before, the static windows converge in it.
  const config::RunConfig cfg = taxidyn::testing::referenceConfig(with(kIterative, {"analysis.max_iterations=1"}));
  const run::Model model = run::buildModel(cfg);
  run::Simulation sim(model);
  MemorySink sink;
  try {
    sim.run({&sink}, nullptr);
    FAIL() << "expected NumericalError";
  } catch (const NumericalError& e) {
    EXPECT_GT(e.time(), 2.0);
    EXPECT_LT(e.time(), 2.6);
    EXPECT_NE(std::string(e.what()).find("the window t = " + taxidyn::shortest(e.time())), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("analysis.max_iterations = 1"), std::string::npos) << e.what();
  }
  // Told to go on, it does, and counts the windows that did not converge.
  const Result r = runSets(with(kIterative, {"analysis.max_iterations=1", "analysis.nonconvergence=warn",
                                             "motion.duration=6.0"}));
  EXPECT_GT(r.stats.unconverged, 0);
  EXPECT_LT(r.stats.unconverged, r.stats.windows);
  EXPECT_EQ(r.out.rows.size(), 3001u);
}

TEST(Iterative, ItsKeysAreRefusedWithOtherMethods) {
  const auto e = taxidyn::testing::configErrorOf(
      [] { taxidyn::testing::referenceConfig({"analysis.iteration_tolerance=1e-6"}); });
  EXPECT_EQ(e.key(), "analysis.iteration_tolerance");
  EXPECT_NE(e.detail().find("only with method = \"iterative\""), std::string::npos) << e.detail();
  const auto f = taxidyn::testing::configErrorOf(
      [] { taxidyn::testing::referenceConfig(with(kIterative, {"analysis.fd_dt=0.0005"})); });
  EXPECT_EQ(f.key(), "analysis.fd_dt");
  const auto g = taxidyn::testing::configErrorOf(
      [] { taxidyn::testing::referenceConfig(with(kIterative, {"analysis.decoupling_estimate=true"})); });
  EXPECT_EQ(g.key(), "analysis.decoupling_estimate");
  for (const char* key : {"analysis.iteration_window=64", "analysis.anderson_depth=3", "analysis.cheap_passes=false",
                          "analysis.causal_first_pass=false"}) {
    const auto h = taxidyn::testing::configErrorOf([&] { taxidyn::testing::referenceConfig({key}); });
    EXPECT_EQ(h.key(), std::string(key).substr(0, std::string(key).find('='))) << key;
    EXPECT_NE(h.detail().find("only with method = \"iterative\""), std::string::npos) << h.detail();
  }
  const auto q = taxidyn::testing::configErrorOf([] {
    taxidyn::testing::referenceConfig({"analysis.method=time-history", "analysis.quasi_static_above=100"});
  });
  EXPECT_EQ(q.key(), "analysis.quasi_static_above");
  const auto z = taxidyn::testing::configErrorOf(
      [] { taxidyn::testing::referenceConfig(with(kIterative, {"analysis.quasi_static_above=0"})); });
  EXPECT_EQ(z.key(), "analysis.quasi_static_above");
  const auto n = taxidyn::testing::configErrorOf(
      [] { taxidyn::testing::referenceConfig(with(kIterative, {"analysis.iteration_window=8"})); });
  EXPECT_EQ(n.key(), "analysis.iteration_window");
}

TEST(Iterative, ACausalFirstPassReachesTheSameFixedPointInFewerPasses) {
  // analysis.causal_first_pass (default true): each window's first pass sees the higher
  // modes driven by its own strut forces as it makes them (the samples ahead on the
  // parabola through the last three, from the last window's at its start) instead of the
  // last window's, held. The same fixed point: the
  // strut forces within the tolerance of the held first pass's; fewer passes.
  const double tol = 1e-7;
  const std::vector<std::string> common{"analysis.tolerance=1e-11", "analysis.iteration_tolerance=1e-7"};
  const Result held = runSets(with(kIterative, with(common, {"analysis.causal_first_pass=false"})));
  const Result causal = runSets(with(kIterative, common));
  for (const char* g : {"nose", "main"}) {
    const std::string name = std::string(g) + ".strut_force";
    const double rel = strutForceDiff(held, causal, g);
    std::printf("causal against held first passes: %s %.3e of its static strut force\n", name.c_str(), rel);
    EXPECT_LT(rel, 3.0 * tol) << name;
  }
  std::printf("passes: held %ld (%.3f a window), causal %ld (%.3f)\n", held.stats.iterations,
              static_cast<double>(held.stats.iterations) / held.stats.windows, causal.stats.iterations,
              static_cast<double>(causal.stats.iterations) / causal.stats.windows);
  EXPECT_EQ(held.stats.windows, causal.stats.windows);
  EXPECT_LT(static_cast<double>(causal.stats.iterations), 0.8 * static_cast<double>(held.stats.iterations));
  EXPECT_EQ(causal.stats.unconverged, 0);
  // Windows above 64 samples (their higher modes stepped, not convolved) cannot follow:
  // the held first pass, the same passes.
  const Result long_held = runSets(with(kIterative, with(common, {"analysis.iteration_window=128",
                                                                   "analysis.causal_first_pass=false"})));
  const Result long_causal = runSets(with(kIterative, with(common, {"analysis.iteration_window=128"})));
  EXPECT_EQ(long_held.stats.iterations, long_causal.stats.iterations);
}
