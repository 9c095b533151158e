// The fatigue and spectra counters against answers known without them: the rainflow
// counts of ASTM E1049-85's own worked example, level crossings of a hand-made signal,
// the Welch density of a sine (its area A²/2) and of white noise (σ²/(fs/2)); the
// streaming counters against whole-history computations written here, whatever the
// window length; no allocation in their steady state.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "support/fatigue_reference.hpp"
#include "taxidyn/stream/fatigue.hpp"

using taxidyn::stream::Chunk;
using taxidyn::stream::Fatigue;
using taxidyn::stream::FatigueOptions;
using taxidyn::stream::LevelCrossings;
using taxidyn::stream::Rainflow;
using taxidyn::stream::RainflowBin;
using taxidyn::stream::Welch;
using taxidyn::testing::astmRainflow;
using taxidyn::testing::binned;
using taxidyn::testing::Cycle;
using taxidyn::testing::directWelch;

namespace {

// Feeds `columns` (one vector per channel, same length) to `f` in windows of `window` rows.
void feed(Fatigue& f, const std::vector<std::vector<double>>& columns, int window, double dt) {
  const int n = static_cast<int>(columns.front().size());
  const int nc = static_cast<int>(columns.size());
  Chunk chunk(window, nc, dt);
  for (int start = 0; start < n; start += window) {
    chunk.first_step = start;
    chunk.rows = std::min(window, n - start);
    for (int i = 0; i < chunk.rows; ++i)
      for (int c = 0; c < nc; ++c) chunk.data(i, c) = columns[c][start + i];
    f.update(chunk);
  }
}

// A load-like history: a few modes, a slow drift and noise (deterministic).
std::vector<double> history(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) {
    const double t = i * 0.001;
    x[i] = 1000.0 + 300.0 * std::sin(2 * std::numbers::pi * 1.7 * t) + 120.0 * std::sin(2 * std::numbers::pi * 11.3 * t) +
           40.0 * std::sin(2 * std::numbers::pi * 47.0 * t) * std::sin(2 * std::numbers::pi * 0.2 * t) + 15.0 * u(rng);
  }
  return x;
}

// A histogram keyed as binned() keys it: (range bin i, mean bin k about `origin`).
std::map<std::pair<int, int>, double> keyed(const std::vector<RainflowBin>& bins, double origin) {
  std::map<std::pair<int, int>, double> out;
  for (const RainflowBin& b : bins) {
    const double w = b.range_high - b.range_low, v = b.mean_high - b.mean_low;
    out[{static_cast<int>(std::lround(b.range_low / w)), static_cast<int>(std::lround((b.mean_low - origin) / v))}] +=
        b.cycles;
  }
  return out;
}

// ---- rainflow ---------------------------------------------------------------------

// ASTM E1049-85, §5.4.4 and its Fig. 6 / Table 4 (rainflow counting of the example
// history A..I = −2, 1, −3, 5, −1, 3, −4, 4, −2): range 3: 0.5 cycle, 4: 1.5, 6: 0.5,
// 8: 1.0, 9: 0.5; no other ranges. The history is sampled here with points on its
// straight lines between the reversals (and a plateau), which must not change the count.
TEST(Rainflow, CountsAstmE1049Example) {
  const std::vector<double> knots{-2, 1, -3, 5, -1, 3, -4, 4, -2};
  std::vector<double> x;
  for (size_t k = 0; k + 1 < knots.size(); ++k) {
    for (int j = 0; j < 4; ++j) x.push_back(knots[k] + (knots[k + 1] - knots[k]) * j / 4.0);
    if (k == 3) x.push_back(knots[k + 1]);  // a plateau of two samples at D = 5
  }
  x.push_back(knots.back());
  Rainflow rf;
  for (double v : x) rf.add(v);
  std::map<double, double> by_range;  // range bin's low edge → cycles
  for (const RainflowBin& b : rf.histogram()) by_range[b.range_low] += b.cycles;
  const std::map<double, double> astm{{3, 0.5}, {4, 1.5}, {6, 0.5}, {8, 1.0}, {9, 0.5}};
  // Range width 0.25 (the finest power of two at which range 9 fits 64 bins), mean width
  // 1/16 (means up to 1 in 32 bins): each range and mean is a bin's low edge. Counts are
  // multiples of 0.5, exact: tolerance 0.
  EXPECT_EQ(rf.binWidth(), 0.25);
  EXPECT_EQ(rf.meanBinWidth(), 0.0625);
  ASSERT_EQ(by_range.size(), astm.size());
  for (const auto& [range, cycles] : astm) EXPECT_EQ(by_range[range], cycles) << "range " << range;
  EXPECT_EQ(rf.totalCycles(), 4.0);
  EXPECT_EQ(rf.maxRange(), 9.0);
  EXPECT_EQ(rf.residueOverflows(), 0);
  // The means, by the standard's steps worked by hand: A–B (range 3, mean −0.5) ½,
  // B–C (4, −1) ½, E–F (4, 1) 1, C–D (8, 1) ½, D–G (9, 0.5) ½ and the residue's G–H (8, 0)
  // ½ and H–I (6, 1) ½.
  std::map<std::pair<double, double>, double> by_bin;
  for (const RainflowBin& b : rf.histogram()) by_bin[{b.range_low, b.mean_low}] += b.cycles;
  const std::map<std::pair<double, double>, double> cycles{{{3, -0.5}, 0.5}, {{4, -1}, 0.5}, {{4, 1}, 1.0},
                                                           {{8, 1}, 0.5},    {{9, 0.5}, 0.5}, {{8, 0}, 0.5},
                                                           {{6, 1}, 0.5}};
  EXPECT_EQ(by_bin, cycles);
}

// The streaming counter equals the whole-history ASTM count, bin for bin (tolerance 0:
// sums of halves), whatever the window the history comes in; the histogram's width is the
// smallest power of two at which every cycle fits.
TEST(Rainflow, StreamingEqualsWholeHistoryWhateverTheWindow) {
  const std::vector<double> x = history(30000, 7), y = history(30000, 8);
  double w = 0, v = 0;
  const double origin = 1000.0;  // about the history's mean, as a run's static value
  const auto whole = binned(astmRainflow(x), origin, &w, &v);
  double total = 0;
  for (const Cycle& c : astmRainflow(x)) total += c.count;
  FatigueOptions o;
  o.rainflow = true;
  o.rainflow_origins = {origin, 0.0};
  for (int window : {1, 7, 256, 4096, 30000}) {
    Fatigue f({"x", "y"}, o, 0.001);
    feed(f, {x, y}, window, 0.001);
    const Rainflow& rf = f.rainflow()[0];
    EXPECT_EQ(keyed(rf.histogram(), origin), whole) << "window " << window;
    EXPECT_EQ(rf.binWidth(), w) << "window " << window;
    EXPECT_EQ(rf.meanBinWidth(), v) << "window " << window;
    EXPECT_EQ(rf.totalCycles(), total) << "window " << window;
    EXPECT_EQ(rf.residueOverflows(), 0);
  }
}

// A residue longer than the stack (a slowly converging oscillation of 200 turning points
// with room for 16): the oldest ranges are counted as half cycles early, the counter says
// how many, and the total stays ASTM's: (turning points − 1) / 2 half-cycle pairs, none closed.
TEST(Rainflow, ResidueBeyondItsRoomIsCountedAsHalfCyclesAndReported) {
  Rainflow rf(0.0, 16);  // origin 0, room for 16
  std::vector<double> x;
  for (int k = 0; k < 200; ++k) x.push_back((k % 2 ? 1.0 : -1.0) * (1000.0 - k));
  for (double v : x) rf.add(v);
  // The last sample is a turning point only once the history ends (histogram()), so
  // 199 were pushed into room for 16: 183 early.
  EXPECT_EQ(rf.residueOverflows(), 199 - 16);
  EXPECT_LE(rf.residueSize(), 16u);
  EXPECT_EQ(rf.totalCycles(), 199 * 0.5);
  EXPECT_EQ(rf.maxRange(), 1000.0 + 999.0);
  double total = 0;
  for (const Cycle& c : astmRainflow(x)) total += c.count;
  EXPECT_EQ(total, 199 * 0.5);  // ASTM: the whole history is residue
}

// ---- level crossings --------------------------------------------------------------

// The hand-made signal 0, 2, −1, 1, 1, 3, 0.5, −2 (linear between samples) and levels
// −1.5, 0, 1, 2.5. Counted by hand (a sample equal to a level is below it):
//   −1.5: up 0, down 1 (0.5 → −2);
//   0:    up 2 (0 → 2, −1 → 1), down 2 (2 → −1, 0.5 → −2);
//   1:    up 2 (0 → 2, 1 → 3; −1 → 1 only touches), down 2 (2 → −1, 3 → 0.5);
//   2.5:  up 1 (1 → 3), down 1 (3 → 0.5).
TEST(LevelCrossings, CountsAHandMadeSignal) {
  const std::vector<double> x{0, 2, -1, 1, 1, 3, 0.5, -2};
  const std::vector<double> levels{-1.5, 0, 1, 2.5};
  const std::vector<long> up{0, 2, 2, 1}, down{1, 2, 2, 1};
  LevelCrossings lc(levels);
  for (double v : x) lc.add(v);
  for (size_t k = 0; k < levels.size(); ++k) {
    EXPECT_EQ(lc.up(k), up[k]) << "level " << levels[k];
    EXPECT_EQ(lc.down(k), down[k]) << "level " << levels[k];
  }
  // The same through the stream, in windows of 1, 3 and 8 rows.
  for (int window : {1, 3, 8}) {
    FatigueOptions o;
    o.crossings = {levels};
    Fatigue f({"x"}, o, 0.01);
    feed(f, {x}, window, 0.01);
    for (size_t k = 0; k < levels.size(); ++k) {
      EXPECT_EQ(f.crossings()[0].up(k), up[k]);
      EXPECT_EQ(f.crossings()[0].down(k), down[k]);
    }
  }
}

// Streaming crossings of a long history equal a direct count over it, whatever the window.
TEST(LevelCrossings, StreamingEqualsWholeHistoryWhateverTheWindow) {
  const std::vector<double> x = history(20000, 3);
  const std::vector<double> levels{600, 900, 1000, 1100, 1400};
  std::vector<long> up(levels.size(), 0), down(levels.size(), 0);
  for (size_t i = 1; i < x.size(); ++i) {
    for (size_t k = 0; k < levels.size(); ++k) {
      up[k] += x[i - 1] <= levels[k] && x[i] > levels[k];
      down[k] += x[i - 1] > levels[k] && x[i] <= levels[k];
    }
  }
  for (int window : {1, 13, 1000, 20000}) {
    FatigueOptions o;
    o.crossings = {levels};
    Fatigue f({"x"}, o, 0.001);
    feed(f, {x}, window, 0.001);
    for (size_t k = 0; k < levels.size(); ++k) {
      EXPECT_EQ(f.crossings()[0].up(k), up[k]);
      EXPECT_EQ(f.crossings()[0].down(k), down[k]);
    }
  }
  EXPECT_GT(up[2], 10);  // the mean level is crossed often: the test sees crossings
}

// ---- Welch ------------------------------------------------------------------------

double area(const Welch& w, int c, int k0, int half_width) {
  double a = 0;
  for (int k = std::max(0, k0 - half_width); k <= std::min(w.bins() - 1, k0 + half_width); ++k) a += w.density(c, k);
  return a * w.frequency(1);
}

// A sine of amplitude A: the density's area over its peak is A²/2. On a bin (f = 100 fs/N)
// the Hann window puts all of it in bins k0 − 1..k0 + 1: 1e-12 relative; off the bins
// (f = 123.4 Hz) within ±6 bins: 2e-4 relative (the Hann leakage beyond). A large offset
// is removed with each segment's mean.
TEST(Welch, SineAreaIsHalfTheAmplitudeSquared) {
  const double fs = 1000, A = 3;
  const int n = 1024;
  for (double f0 : {100 * fs / n, 123.4}) {
    Welch w(1, n, 1 / fs);
    for (int i = 0; i < 40000; ++i) {
      const double x = 5000.0 + A * std::sin(2 * std::numbers::pi * f0 * i / fs + 0.3);
      w.add(&x);
    }
    EXPECT_EQ(w.segments(), (40000 - n) / (n / 2) + 1);
    const int k0 = static_cast<int>(std::lround(f0 * n / fs));
    int peak = 0;
    for (int k = 0; k < w.bins(); ++k)
      if (w.density(0, k) > w.density(0, peak)) peak = k;
    EXPECT_EQ(peak, k0);
    if (f0 == 100 * fs / n) {
      EXPECT_NEAR(area(w, 0, k0, 1), A * A / 2, 1e-12 * A * A / 2);
    } else {
      EXPECT_NEAR(area(w, 0, k0, 6), A * A / 2, 2e-4 * A * A / 2);
    }
  }
}

// White noise of variance σ²: a flat one-sided density σ²/(fs/2). The mean over bins
// 2..N/2−1 (bins 0 and 1 are touched by the mean's removal) of ~2000 segments has a
// statistical spread of ~0.3 %; tolerance 2 %.
TEST(Welch, WhiteNoiseLevelIsVarianceOverHalfTheRate) {
  const double fs = 2000, sigma = 2;
  const int n = 256;
  Welch w(1, n, 1 / fs);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, sigma);
  for (int i = 0; i < 1 << 18; ++i) {
    const double x = g(rng);
    w.add(&x);
  }
  double mean = 0;
  for (int k = 2; k < n / 2; ++k) mean += w.density(0, k) / (n / 2 - 2);
  EXPECT_NEAR(mean, sigma * sigma / (fs / 2), 0.02 * sigma * sigma / (fs / 2));
  EXPECT_DOUBLE_EQ(w.frequency(1), fs / n);
}

// The streaming estimate equals a direct-DFT Welch of the whole history (1e-10 of the
// largest density), and is the same to the bit whatever the window.
TEST(Welch, StreamingEqualsWholeHistoryWhateverTheWindow) {
  const std::vector<double> x = history(3000, 5), y = history(3000, 6);
  const int n = 64;
  const double fs = 1000;
  const std::vector<double> px = directWelch(x, n, fs), py = directWelch(y, n, fs);
  const double top = *std::max_element(px.begin(), px.end());
  FatigueOptions o;
  o.psd_segment = n;
  std::vector<double> first;
  for (int window : {1, 5, 64, 999, 3000}) {
    Fatigue f({"x", "y"}, o, 1 / fs);
    feed(f, {x, y}, window, 1 / fs);
    const Welch& w = *f.welch();
    ASSERT_EQ(w.segments(), (3000 - n) / (n / 2) + 1);
    std::vector<double> got;
    for (int k = 0; k < w.bins(); ++k) {
      EXPECT_NEAR(w.density(0, k), px[k], 1e-10 * top) << "bin " << k;
      EXPECT_NEAR(w.density(1, k), py[k], 1e-10 * top) << "bin " << k;
      got.push_back(w.density(0, k));
    }
    if (first.empty()) first = got;
    EXPECT_EQ(got, first) << "window " << window;
  }
}

// ---- the set ----------------------------------------------------------------------

// In its steady state the update allocates nothing (rainflow, crossings and Welch on).
TEST(Fatigue, UpdateDoesNotAllocate) {
  FatigueOptions o;
  o.rainflow = true;
  o.psd_segment = 128;
  o.crossings = {{900, 1000, 1100}, {}};
  Fatigue f({"x", "y"}, o, 0.001);
  const std::vector<double> x = history(5000, 1), y = history(5000, 2);
  feed(f, {x, y}, 500, 0.001);  // warm: the histograms have their width
  Chunk chunk(500, 2, 0.001);
  for (int i = 0; i < 500; ++i) {
    chunk.data(i, 0) = x[i] * 1.5;  // beyond the ranges so far: the histogram coarsens
    chunk.data(i, 1) = y[i];
  }
  chunk.rows = 500;
  taxidyn::testing::g_news = 0;
  taxidyn::testing::g_count = true;
  for (int k = 0; k < 10; ++k) f.update(chunk);
  taxidyn::testing::g_count = false;
  EXPECT_EQ(taxidyn::testing::g_news.load(), 0);
}

// A checkpoint's state: counters stopped after 7000 samples (inside a PSD segment and
// with a residue), their state restored into new ones that go on, give the uninterrupted
// run's files byte for byte; a state of other outputs is refused.
TEST(Fatigue, AStateRestoredGoesOnAsTheUninterruptedRun) {
  FatigueOptions o;
  o.rainflow = true;
  o.rainflow_origins = {1000.0, 1000.0};
  o.psd_segment = 256;
  o.crossings = {{900, 1000, 1100}, {}};
  const std::vector<double> x = history(20000, 21), y = history(20000, 22);
  Fatigue whole({"x", "y"}, o, 0.001);
  feed(whole, {x, y}, 500, 0.001);
  auto part = [](const std::vector<double>& v, size_t from, size_t to) {
    return std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(from), v.begin() + static_cast<std::ptrdiff_t>(to));
  };
  Fatigue first({"x", "y"}, o);
  feed(first, {part(x, 0, 7000), part(y, 0, 7000)}, 500, 0.001);
  ASSERT_GT(first.rainflow()[0].residueSize(), 2u);
  const taxidyn::stream::FatigueState saved = first.state();
  ASSERT_NE(saved.welch.fill, 0);  // stopped inside a segment
  Fatigue second({"x", "y"}, o);
  second.restore(saved);
  feed(second, {part(x, 7000, 20000), part(y, 7000, 20000)}, 333, 0.001);
  EXPECT_EQ(second.rainflowCsv(), whole.rainflowCsv());
  EXPECT_EQ(second.crossingsCsv(), whole.crossingsCsv());
  EXPECT_EQ(second.psdCsv(), whole.psdCsv());
  EXPECT_EQ(second.welch()->segments(), (20000 - 256) / 128 + 1);
  FatigueOptions other = o;
  other.psd_segment = 0;
  Fatigue wrong({"x", "y"}, other);
  EXPECT_THROW(wrong.restore(saved), std::invalid_argument);
}

// The CSV files: their headers and a row of each, numbers in shortest round trip.
TEST(Fatigue, CsvFilesHaveTheirHeaders) {
  FatigueOptions o;
  o.rainflow = true;
  o.psd_segment = 8;
  o.crossings = {{0.5}};
  Fatigue f({"a"}, o, 0.5);
  feed(f, {{-2, 1, -3, 5, -1, 3, -4, 4, -2}}, 4, 0.5);
  const std::string rf = f.rainflowCsv(), lc = f.crossingsCsv(), psd = f.psdCsv();
  EXPECT_EQ(rf.substr(0, rf.find('\n')), "channel,range_low,range_high,mean_low,mean_high,cycles");
  // Range 3 (−2 → 1, mean −0.5): a half cycle in [3, 3.25) × [−0.5, −0.4375).
  EXPECT_NE(rf.find("\na,3,3.25,-0.5,-0.4375,0.5\n"), std::string::npos) << rf;
  // 0.5 is crossed up by −2 → 1, −3 → 5, −1 → 3, −4 → 4 and down by the others: 4 and 4.
  EXPECT_EQ(lc, "channel,level,up,down\na,0.5,4,4\n");
  // One segment of 8 at fs = 2: bins at 0, 0.25, .., 1.
  EXPECT_EQ(psd.substr(0, psd.find('\n')), "frequency,a");
  EXPECT_EQ(std::count(psd.begin(), psd.end(), '\n'), 1 + 5);
  EXPECT_EQ(psd.substr(psd.find('\n') + 1, 2), "0,");
}

}  // namespace
