// The exceedance counter of the ride statistics against histories whose answers are
// known: a hand-made piecewise-linear acceleration (crossings, times and positions exact)
// and a sinusoid (time beyond in closed form); its list bound, its state and allocations.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "taxidyn/stream/exceedances.hpp"

using taxidyn::stream::Exceedance;
using taxidyn::stream::Exceedances;
using taxidyn::stream::ExceedanceState;

namespace {

// A position that is not linear in time (an accelerating roll), as a run's X(t) can be.
double where(double t) { return 3.0 + 2.0 * t + 0.25 * t * t; }

// The hand-made history: knots (t, a), linear between them, threshold 0.4. Its intervals
// beyond ±0.4, worked out by hand from the knots:
//   +: [0.5, 1.5] peak 0.8 at 1;  −: [2 + 2/3, 3.5] peak −0.6 at 3;  +: [4.5, 5.3] peak 1 at 5;
//   −: [5.7, 6.5] peak −1 at 6 (one sample interval takes it from above +0.4 to below −0.4);
//   +: [7 + 2/3, 8] peak 0.5 at 8, under way at the end.
const std::vector<double> kT{0, 1, 2, 3, 4, 5, 6, 7, 8};
const std::vector<double> kA{0, 0.8, 0.0, -0.6, -0.2, 1.0, -1.0, 0.2, 0.5};
struct Expected {
  int sign;
  double t_start, t_end, peak, t_peak;
};
const Expected kIntervals[] = {{1, 0.5, 1.5, 0.8, 1.0},
                               {-1, 2.0 + 2.0 / 3.0, 3.5, -0.6, 3.0},
                               {1, 4.5, 5.3, 1.0, 5.0},
                               {-1, 5.7, 6.5, -1.0, 6.0},
                               {1, 7.0 + 2.0 / 3.0, 8.0, 0.5, 8.0}};

// The history at t, on its lines.
double handMade(double t) {
  size_t i = 0;
  while (i + 2 < kT.size() && t >= kT[i + 1]) ++i;
  return kA[i] + (kA[i + 1] - kA[i]) * (t - kT[i]) / (kT[i + 1] - kT[i]);
}

// Feeds the hand-made history sampled `per` times per knot interval (the knots among
// the samples), from sample `from` to sample `to` (exclusive).
void feedHandMade(Exceedances& e, int per, int from = 0, int to = -1) {
  const int n = 8 * per + 1;
  if (to < 0) to = n;
  for (int k = from; k < to; ++k) {
    const double t = static_cast<double>(k) / per;
    e.add(t, handMade(t));
  }
}

void expectSame(const ExceedanceState& a, const ExceedanceState& b) {
  auto same = [](const Exceedance& x, const Exceedance& y) {
    return x.sign == y.sign && x.t_start == y.t_start && x.t_end == y.t_end && x.x_start == y.x_start &&
           x.x_end == y.x_end && x.peak == y.peak && x.t_peak == y.t_peak && x.x_peak == y.x_peak;
  };
  EXPECT_EQ(a.count_above, b.count_above);
  EXPECT_EQ(a.count_below, b.count_below);
  EXPECT_EQ(a.time_closed, b.time_closed);
  ASSERT_EQ(a.listed.size(), b.listed.size());
  for (size_t i = 0; i < a.listed.size(); ++i) EXPECT_TRUE(same(a.listed[i], b.listed[i])) << i;
  EXPECT_EQ(a.in, b.in);
  if (a.in != 0) {
    EXPECT_TRUE(same(a.current, b.current));
  }
  EXPECT_EQ(a.started, b.started);
  EXPECT_EQ(a.t_last, b.t_last);
  EXPECT_EQ(a.a_last, b.a_last);
}

}  // namespace

TEST(Exceedances, HandMadeHistoryGivesTheCrossingsTimesAndPositionsExactly) {
  for (int per : {1, 4, 10}) {  // the knots alone, and samples on the lines between them
    Exceedances e(0.4, where);
    feedHandMade(e, per);
    EXPECT_EQ(e.count(), 5) << per;
    EXPECT_EQ(e.countAbove(), 3) << per;
    EXPECT_EQ(e.countBelow(), 2) << per;
    double total = 0;
    for (const Expected& x : kIntervals) total += x.t_end - x.t_start;
    EXPECT_NEAR(e.timeBeyond(), total, 1e-12) << per;  // 3.7666…
    ASSERT_EQ(e.listed().size(), 4u) << per;
    ASSERT_TRUE(e.open());
    for (size_t i = 0; i < 5; ++i) {
      const Exceedance got = i < 4 ? e.listed()[i] : e.current();
      const Expected& want = kIntervals[i];
      EXPECT_EQ(got.sign, want.sign) << per << " #" << i;
      EXPECT_NEAR(got.t_start, want.t_start, 1e-12) << per << " #" << i;
      EXPECT_NEAR(got.t_end, want.t_end, 1e-12) << per << " #" << i;
      EXPECT_NEAR(got.x_start, where(want.t_start), 1e-12) << per << " #" << i;
      EXPECT_NEAR(got.x_end, where(want.t_end), 1e-12) << per << " #" << i;
      EXPECT_NEAR(got.peak, want.peak, 1e-12) << per << " #" << i;  // a knot, among the samples
      EXPECT_NEAR(got.t_peak, want.t_peak, 1e-12) << per << " #" << i;
      EXPECT_NEAR(got.x_peak, where(want.t_peak), 1e-12) << per << " #" << i;
    }
  }
}

TEST(Exceedances, TheThresholdItselfIsNotBeyond) {
  // |a| > threshold, strictly: touching 0.4 is no exceedance; one leaving it starts there.
  Exceedances e(0.4);
  double t = 0;
  for (double a : {0.0, 0.4, 0.0, -0.4, 0.0}) e.add(t++, a);
  EXPECT_EQ(e.count(), 0);
  EXPECT_EQ(e.timeBeyond(), 0.0);
  Exceedances f(0.4);
  f.add(0.0, 0.4);
  f.add(1.0, 0.6);
  f.add(2.0, 0.4);
  ASSERT_EQ(f.listed().size(), 1u);
  EXPECT_EQ(f.listed()[0].t_start, 0.0);
  EXPECT_EQ(f.listed()[0].t_end, 2.0);
  EXPECT_EQ(f.listed()[0].peak, 0.6);
  // Beyond from the first sample: the interval starts there.
  Exceedances g(0.4);
  g.add(1.0, -0.9);
  g.add(2.0, -0.3);
  ASSERT_EQ(g.listed().size(), 1u);
  EXPECT_EQ(g.listed()[0].t_start, 1.0);
  EXPECT_NEAR(g.listed()[0].t_end, 1.0 + 0.5 / 0.6, 1e-15);
}

TEST(Exceedances, SinusoidTimeBeyondIsTheClosedFormWithinTheSampleSpacing) {
  // a = A sin(ωt) beyond ±th for 2(π − 2 asin(th/A))/ω of each period: the first and
  // third quarters' arcs. Each crossing found on the chord between samples h apart is
  // off the sine's by at most h²·|a''|/(8|a'|) there: |a''| = ω²·th, |a'| = ω·sqrt(A² − th²).
  const double A = 1.3, th = 0.4, omega = 2.0 * M_PI * 2.0, h = 1e-4;
  const int periods = 10;
  const long n = std::lround(periods * 2.0 * M_PI / omega / h);
  Exceedances e(th);
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * h;
    e.add(t, A * std::sin(omega * t));
  }
  const double per_crossing = h * h * omega * th / (8.0 * std::sqrt(A * A - th * th));
  const double each = (M_PI - 2.0 * std::asin(th / A)) / omega;  // one interval
  EXPECT_EQ(e.countAbove(), periods);
  EXPECT_EQ(e.countBelow(), periods);
  EXPECT_FALSE(e.open());
  EXPECT_NEAR(e.timeBeyond(), 2.0 * periods * each, 4.0 * periods * per_crossing);
  ASSERT_EQ(e.listed().size(), 2u * periods);
  for (size_t i = 0; i < e.listed().size(); ++i) {
    const Exceedance& x = e.listed()[i];
    EXPECT_EQ(x.sign, i % 2 == 0 ? 1 : -1) << i;
    EXPECT_NEAR(x.t_end - x.t_start, each, 2.0 * per_crossing) << i;
    // Its peak: the sample nearest the crest, within h/2 of it and h²ω²A/8 below it.
    const double crest = (0.25 + 0.5 * static_cast<double>(i)) * 2.0 * M_PI / omega;
    EXPECT_NEAR(x.t_peak, crest, 0.5 * h + 1e-12) << i;
    EXPECT_NEAR(std::abs(x.peak), A, A * omega * omega * h * h / 8.0) << i;
  }
}

TEST(Exceedances, TheListIsBoundedAndTheCountsAndTimeStayWhole) {
  // 3000 pulses above 0.5 (triangles 0 → 1 → 0 over 4 samples): 1000 listed, every one
  // counted and timed; the first 1000 are the ones kept.
  const int pulses = 3000;
  Exceedances e(0.5, {}, 1000);
  long k = 0;
  for (int p = 0; p < pulses; ++p) {
    for (double a : {0.0, 0.5 + 0.25, 1.0, 0.75}) e.add(static_cast<double>(k++), a);
  }
  e.add(static_cast<double>(k), 0.0);
  EXPECT_EQ(e.count(), pulses);
  ASSERT_EQ(e.listed().size(), 1000u);
  // Each pulse: up through 0.5 at 2/3 of its first interval, down at 2/3 of its fourth (from 0.75 to 0 crossing 0.5).
  const double each = (3.0 + 1.0 / 3.0) - (0.0 + 2.0 / 3.0);
  EXPECT_NEAR(e.timeBeyond(), pulses * each, 1e-9 * pulses);
  EXPECT_NEAR(e.listed().back().t_start, 999 * 4 + 2.0 / 3.0, 1e-9);
}

TEST(Exceedances, AddDoesNotAllocateEvenWhenListing) {
  using taxidyn::testing::g_count;
  using taxidyn::testing::g_news;
  Exceedances e(0.4, where);  // the list's room is reserved here
  g_news = 0;
  g_count = true;
  for (long k = 0; k < 200000; ++k) {
    const double t = static_cast<double>(k) * 1e-3;
    e.add(t, std::sin(37.0 * t));
  }
  g_count = false;
  EXPECT_EQ(g_news.load(), 0);
  EXPECT_GT(e.count(), 1000);  // the list filled up on the way
  EXPECT_EQ(e.listed().size(), 1000u);
}

TEST(Exceedances, RestoredMidIntervalContinuesBitForBit) {
  // Cut the hand-made history at every sample (inside and outside intervals, the open
  // one at the end included): a counter restored from the state there and fed the rest
  // ends in the state of one fed it whole.
  const int per = 10, n = 8 * per + 1;
  Exceedances whole(0.4, where);
  feedHandMade(whole, per);
  for (int cut = 0; cut <= n; ++cut) {
    Exceedances first(0.4, where);
    feedHandMade(first, per, 0, cut);
    Exceedances second(0.4, where);
    second.restore(first.state());
    feedHandMade(second, per, cut, n);
    SCOPED_TRACE(cut);
    expectSame(second.state(), whole.state());
  }
}
