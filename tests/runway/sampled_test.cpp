// Sampled tables (docs/runway-measured.md): streamed files read through a bounded
// window, the profilers' columns format, the smooth interpolant, the high-pass filter.
#include "sampled_table.hpp"

#include "iso8608.hpp"

#include <gtest/gtest.h>

#include "support/config_error.hpp"
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "taxidyn/common/error.hpp"
#include "taxidyn/runway/profile.hpp"

namespace taxidyn::runway {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

using taxidyn::testing::configErrorOf;

bool contains(const ConfigError& e, const std::string& s) { return std::string(e.what()).find(s) != std::string::npos; }

class Sampled : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) / ("taxidyn_sampled_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& text, const std::string& name = "profile.csv") {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  // A rough, non-uniformly sampled table as CSV text (%.17g: the doubles round-trip).
  std::string roughCsv(int n, unsigned seed = 7, double h = 0.01) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.5, 1.5), e(-0.002, 0.002);
    std::string s = "distance,elevation\n";
    double x = 3.0, r = 0.0;
    char line[96];
    for (int i = 0; i < n; ++i) {
      std::snprintf(line, sizeof line, "%.17g,%.17g\n", x, r);
      s += line;
      x += h * u(rng);
      r += e(rng);
    }
    return s;
  }
  TabulatedParams streamed(const std::string& path, double scale = 1.0, double offset = 0.0) {
    TabulatedParams t;
    t.file = path;
    t.scale = scale;
    t.offset = offset;
    scanProfile(t, "t");
    return t;
  }

  fs::path dir_;
};

// ---- Streaming: the same bits as the table in memory, whatever the window -----------

TEST_F(Sampled, StreamedLinearTableIsBitIdenticalToTheTableInMemory) {
  const std::string path = write(roughCsv(20000));
  TabulatedParams mem = readProfileCsv(path);
  mem.scale = 1.7;
  mem.offset = -2.5;
  const Profile a({{"t", mem}});
  const TabulatedParams st = streamed(path, 1.7, -2.5);
  EXPECT_EQ(st.rows, 20000);
  EXPECT_EQ(st.first, mem.x.front() - 2.5);
  EXPECT_EQ(st.last, mem.x.back() - 2.5);
  const Profile b({{"t", st}});
  ASSERT_EQ(b.tableEnds().size(), 1u);
  EXPECT_EQ(b.tableEnds()[0].x, a.tableEnds()[0].x);
  // A monotone sweep as the integrators go, with steps back to a step's start.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> step(0.0, 0.05), back(0.0, 0.3);
  int checked = 0;
  for (double x = -1.0; x < mem.x.back() + 5.0; x += step(rng)) {
    const double xp = x - (checked % 7 == 0 ? back(rng) : 0.0);
    EXPECT_EQ(b.evalOnPiece(x, xp).height, a.evalOnPiece(x, xp).height) << x;
    EXPECT_EQ(b.evalOnPiece(x, xp).slope, a.evalOnPiece(x, xp).slope) << x;
    EXPECT_EQ(b.nextBreak(xp), a.nextBreak(xp)) << xp;
    ++checked;
  }
  EXPECT_GT(checked, 4000);
}

TEST_F(Sampled, HeightsDoNotDependOnTheWindowOrTheOrderOfQueries) {
  // Smooth and high-pass filtered: the most state behind the interface.
  TabulatedParams t = streamed(write(roughCsv(30000)));
  t.smooth = true;
  t.highpass = 20.0;
  const auto small = makeSampledTable(t, "t", 64);
  const auto large = makeSampledTable(t, "t", 1 << 16);
  const auto fresh = makeSampledTable(t, "t");
  std::vector<double> xs;
  for (double x = 0.0; x < t.last + 1.0; x += 0.0371) xs.push_back(x);
  std::vector<ProfileSample> sweep;
  for (double x : xs) sweep.push_back(large->evalOnPiece(x, x));
  // The small window, queried in a shuffled order (every query behind it starts the
  // file again), and a fresh table queried from the middle on (a resumed run).
  std::vector<std::size_t> order(xs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937(11));
  order.resize(400);
  for (std::size_t i : order) {
    const ProfileSample s = small->evalOnPiece(xs[i], xs[i]);
    EXPECT_EQ(s.height, sweep[i].height) << xs[i];
    EXPECT_EQ(s.slope, sweep[i].slope) << xs[i];
  }
  EXPECT_GE(small->rewinds(), 5);  // the window doubles at each, up to the whole table
  for (std::size_t i = xs.size() / 2; i < xs.size(); ++i) {
    const ProfileSample s = fresh->evalOnPiece(xs[i], xs[i]);
    ASSERT_EQ(s.height, sweep[i].height) << xs[i];
    ASSERT_EQ(s.slope, sweep[i].slope) << xs[i];
  }
  EXPECT_EQ(fresh->rewinds(), 0);
  EXPECT_EQ(large->rewinds(), 0);
}

TEST_F(Sampled, SteadyQueriesNeitherAllocateNorStartTheFileAgain) {
  TabulatedParams t = streamed(write(roughCsv(100000)));
  for (int variant = 0; variant < 3; ++variant) {
    SCOPED_TRACE(variant);
    t.smooth = variant >= 1;
    t.highpass = variant == 2 ? 5.0 : 0.0;
    const auto f = makeSampledTable(t, "t");
    // Warm up over the first tenth (the buffers grow to their size), then sweep the rest
    // as the adaptive integrator does: stages forward, a rejected step back to its start.
    double x = 3.0;
    for (; x < 3.0 + 0.1 * (t.last - 3.0); x += 0.013) f->evalOnPiece(x, x);
    taxidyn::testing::g_news = 0;
    taxidyn::testing::g_count = true;
    double sum = 0.0;
    for (int k = 0; x < t.last; ++k, x += 0.013) {
      const double start = x;
      for (double c : {0.0, 0.2, 0.3, 0.8, 8.0 / 9, 1.0}) sum += f->evalOnPiece(start + c * 0.013, start).height;
      if (k % 5 == 0) sum += f->evalOnPiece(start, start).height + f->nextBreak(start);
    }
    taxidyn::testing::g_count = false;
    EXPECT_EQ(taxidyn::testing::g_news.load(), 0);
    EXPECT_EQ(f->rewinds(), 0);
    EXPECT_TRUE(std::isfinite(sum));
  }
}

TEST_F(Sampled, AChangedFileIsAConfigErrorNotACrash) {
  const std::string path = write(roughCsv(1000));
  const TabulatedParams t = streamed(path);
  write(roughCsv(500));  // shorter now
  const Profile p({{"t", t}});
  const ConfigError e = configErrorOf([&] { p.height(t.last - 0.001); });
  EXPECT_EQ(e.file(), path);
  EXPECT_TRUE(contains(e, "changed while the run was reading it")) << e.what();
}

// ---- The columns format of profilers and the scan ---------------------------------

TEST_F(Sampled, ColumnsFormatSkipsHeaderLinesAndReadsTheColumnsAskedFor) {
  const std::string text =
      "Profiler export\n"
      "Sample interval: 0.25 ft\n"
      "Distance(ft)  Left(in)  Right(in)\n"
      "0.00\t0.010  0.020\n"
      "0.25 , 0.015,0.030\n"
      "\n"
      "0.50   0.012   -0.01  extra\n";
  TabulatedParams t;
  t.file = write(text, "export.txt");
  t.layout.format = ProfileFormat::Columns;
  t.layout.elevation_column = 3;
  const TabulatedParams m = readProfile(t);
  ASSERT_EQ(m.x.size(), 3u);
  EXPECT_EQ(m.x[1], 0.25);
  EXPECT_EQ(m.r[0], 0.020);
  EXPECT_EQ(m.r[2], -0.01);
  // The same with the header lines counted, and units: feet and inches into inches.
  t.layout.header_lines = 3;
  t.distance_factor = 12.0;
  t.offset = 100.0;
  const TabulatedParams c = readProfile(t);
  ASSERT_EQ(c.x.size(), 3u);
  EXPECT_EQ(c.x[2], 106.0);
  // Too many header lines, or a column no line has.
  t.layout.header_lines = 7;
  ConfigError e = configErrorOf([&] { readProfile(t); });
  EXPECT_EQ(e.key(), "header_lines");
  EXPECT_TRUE(contains(e, "skips every line of the file (7 lines)")) << e.what();
  t.layout.header_lines = 3;
  t.layout.elevation_column = 5;
  e = configErrorOf([&] { readProfile(t); });
  EXPECT_EQ(e.key(), "line 4");
  EXPECT_TRUE(contains(e, "found 3 fields; expected at least 5 fields")) << e.what();
  t.layout.header_lines = -1;
  e = configErrorOf([&] { readProfile(t); });
  EXPECT_TRUE(contains(e, "no line has the 5 fields that column 5 needs; the widest has 4")) << e.what();
}

TEST_F(Sampled, ScanChecksThePointsAfterOffsetAndTheKinks) {
  const std::string path = write("0,0\n1,1\n2,0\n3,1\n");
  TabulatedParams t;
  t.file = path;
  t.smooth = true;
  t.kinks = {1.0, 2.0};
  scanProfile(t, "bump");
  EXPECT_EQ(t.kink_rows, (std::vector<long>{1, 2}));
  EXPECT_EQ(t.rows, 4);
  t.kinks = {1.5};
  ConfigError e = configErrorOf([&] { scanProfile(t, "bump"); });
  EXPECT_EQ(e.key(), "runway.bump.kinks");
  EXPECT_TRUE(contains(e, "kink 1.5 is not a distance of the table: it lies between the points at 1 and 2")) << e.what();
  t.kinks = {4.0};
  e = configErrorOf([&] { scanProfile(t, "bump"); });
  EXPECT_TRUE(contains(e, "kink 4 is beyond the table's last distance 3")) << e.what();
  t.kinks = {-1.0};
  e = configErrorOf([&] { scanProfile(t, "bump"); });
  EXPECT_TRUE(contains(e, "before the table's first distance 0")) << e.what();
  // Distances that the offset makes equal.
  TabulatedParams o;
  o.file = write("0,0\n1e-30,1\n", "tiny.csv");
  o.offset = 1.0;
  e = configErrorOf([&] { scanProfile(o, "bump"); });
  EXPECT_EQ(e.key(), "line 2");
  EXPECT_TRUE(contains(e, "point 2 distance 1 is not greater than the previous 1")) << e.what();
}

// ---- The smooth interpolant -------------------------------------------------------

// A smooth test profile and its slope.
double wave(double x) { return 0.3 * std::sin(2 * kPi * x / 7.0) + 0.1 * std::cos(2 * kPi * x / 2.3); }
double waveSlope(double x) {
  return 0.3 * 2 * kPi / 7.0 * std::cos(2 * kPi * x / 7.0) - 0.1 * 2 * kPi / 2.3 * std::sin(2 * kPi * x / 2.3);
}

TabulatedParams jittered(double h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.7, 1.3);
  TabulatedParams t;
  t.file = "wave.csv";
  for (double x = 0.0; x < 30.0; x += h * u(rng)) {
    t.x.push_back(x);
    t.r.push_back(wave(x));
  }
  t.smooth = true;
  return t;
}

TEST(Smooth, InterpolationConvergesAtThirdOrderOrBetterOnNonUniformSamples) {
  double previous = 0.0;
  for (double h : {0.2, 0.1, 0.05, 0.025}) {
    const TabulatedParams t = jittered(h, 5);
    const Profile p({{"w", t}});
    double err = 0.0;
    for (double x = 0.0; x < t.x.back(); x += 0.00731) err = std::max(err, std::abs(p.height(x) - wave(x)));
    if (previous > 0.0) {
      // 4 for the spline inside, 3 near the ends (their one-sided three-point slopes
      // are second order); the jitter moves it a little.
      const double order = std::log2(previous / err);
      EXPECT_GE(order, 2.8) << "h = " << h << ", error " << err;
    }
    previous = err;
  }
  EXPECT_LT(previous, 2e-5);  // h = 0.025 on a 2.3-long wave
}

TEST(Smooth, SlopeAndCurvatureAreContinuousAtSamplesAndBreakOnlyAtTheEndsAndKinks) {
  TabulatedParams t = jittered(0.1, 9);
  const Profile p({{"w", t}});
  // The curvature of the cubic on one side of x, from its slopes at x and x + side.
  auto curvature = [&](double x, double side) {
    return (p.evalOnPiece(x + side, x + side / 2).slope - p.evalOnPiece(x, x + side / 2).slope) / side;
  };
  for (std::size_t i = 1; i + 1 < t.x.size(); ++i) {
    const double left = p.evalOnPiece(t.x[i], t.x[i] - 1e-9).slope, right = p.slope(t.x[i]);
    ASSERT_NEAR(left, right, 1e-12) << "sample " << i;  // C1 by construction
    // C2 (the spline's slopes): the two sides differ by the third derivative over 1e-4
    // (|r'''| <= 2.1 here: 2e-4); three-point slopes would leave jumps near 0.1.
    ASSERT_NEAR(curvature(t.x[i], -1e-4), curvature(t.x[i], 1e-4), 1e-3) << "sample " << i;
    // The slope's error: O(h^3) inside, the three-point one near the ends
    // (r'''·h0·h1/6 <= 2.04·0.13²/6 = 5.7e-3).
    ASSERT_NEAR(right, waveSlope(t.x[i]), 6e-3) << "sample " << i;
  }
  EXPECT_EQ(p.nextBreak(-1.0), t.x.front());
  EXPECT_EQ(p.nextBreak(t.x.front()), t.x.back());
  EXPECT_EQ(p.nextBreak(t.x.back()), kNoBreak);
  // A V marked as a kink is exact on both sides; unmarked, it is rounded off.
  TabulatedParams v;
  v.file = "v.csv";
  for (int i = -20; i <= 20; ++i) {
    v.x.push_back(0.1 * i);
    v.r.push_back(std::abs(0.1 * i));
  }
  v.smooth = true;
  const Profile rounded({{"v", v}});
  v.kinks = {v.x[20]};
  const Profile marked({{"v", v}});
  EXPECT_EQ(marked.nextBreak(-1.0), 0.0);
  double err_marked = 0.0, err_rounded = 0.0;
  for (double x = -1.9; x < 1.9; x += 0.001) {
    err_marked = std::max(err_marked, std::abs(marked.height(x) - std::abs(x)));
    err_rounded = std::max(err_rounded, std::abs(rounded.height(x) - std::abs(x)));
  }
  EXPECT_LT(err_marked, 1e-12);
  EXPECT_GT(err_rounded, 1e-3);
  EXPECT_NEAR(marked.slope(0.0), 1.0, 1e-12);
  EXPECT_NEAR(marked.evalOnPiece(0.0, -0.01).slope, -1.0, 1e-12);
  // Held beyond the ends.
  EXPECT_EQ(marked.height(-5.0), 2.0);
  EXPECT_EQ(marked.height(5.0), 2.0);
  EXPECT_EQ(marked.slope(5.0), 0.0);
}

// ---- The high-pass filter ---------------------------------------------------------

// Amplitude of the sin/cos component of wavelength lambda in the filtered samples of
// [a, b] (least squares over whole periods), from the samples every h (between them
// the linear interpolant's chords would add their own error).
double amplitudeOf(const Profile& p, double lambda, double a, double b, double h) {
  double s = 0.0, c = 0.0;
  int n = 0;
  const double k = 2 * kPi / lambda;
  for (int i = static_cast<int>(std::ceil(a / h)); i * h < b; ++i, ++n) {
    const double x = i * h;
    const double r = p.height(x);
    s += r * std::sin(k * x);
    c += r * std::cos(k * x);
  }
  return 2.0 * std::hypot(s, c) / n;
}

TabulatedParams sampledSine(double lambda, double length, double h, double cutoff) {
  TabulatedParams t;
  t.file = "sine.csv";
  for (int i = 0; i * h <= length; ++i) {
    t.x.push_back(i * h);
    t.r.push_back(std::sin(2 * kPi * i * h / lambda));
  }
  t.highpass = cutoff;
  return t;
}

TEST(HighPass, TransmitsShortWavesRemovesLongOnesAndHalvesTheCutoff) {
  constexpr double kCutoff = 10.0;
  EXPECT_NEAR(highPassBoxLength(), 0.31892, 1e-5);
  EXPECT_NEAR(highPassTransmission(kCutoff, kCutoff), 0.5, 1e-12);
  struct Case {
    double lambda, lo, hi;  // measured amplitude within [lo, hi]
  };
  for (const Case& c : {Case{1.0, 0.99, 1.01}, Case{3.0, 0.99, 1.01}, Case{10.0, 0.49, 0.51},
                        Case{20.0, 0.145, 0.165}, Case{100.0, 0.0, 0.01}}) {
    SCOPED_TRACE(c.lambda);
    // 400 m at 5 cm; measured away from the ends by two cutoffs.
    const Profile p({{"s", sampledSine(c.lambda, 400.0, 0.05, kCutoff)}});
    const double a = 20.0, b = a + c.lambda * std::floor(360.0 / c.lambda);
    const double amp = amplitudeOf(p, c.lambda, a, b, 0.05);
    EXPECT_GE(amp, c.lo);
    EXPECT_LE(amp, c.hi);
    // And the transfer function it is built to have, within the sampling's effect.
    EXPECT_NEAR(amp, highPassTransmission(c.lambda, kCutoff), 2e-3);
  }
}

TEST(HighPass, RemovesALinearDriftToTheEndsOnNonUniformSamples) {
  // A grade of 2 % from 250 over 300 m, sampled every 2.5 to 7.5 cm: the point
  // reflections at the ends keep a line a line, so nothing of it is left anywhere.
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  TabulatedParams drift, wavy;
  drift.file = wavy.file = "drift.csv";
  for (double x = 0.0; x < 300.0; x += 0.05 * u(rng)) {
    drift.x.push_back(x);
    drift.r.push_back(250.0 + 0.02 * x);
    wavy.x.push_back(x);
    wavy.r.push_back(250.0 + 0.02 * x + 0.01 * std::sin(2 * kPi * x / 2.0));
  }
  drift.highpass = wavy.highpass = 10.0;
  const Profile p({{"d", drift}}), q({{"w", wavy}});
  double worst = 0.0;
  for (double x = -1.0; x < drift.x.back() + 1.0; x += 0.0123) worst = std::max(worst, std::abs(p.height(x)));
  EXPECT_LT(worst, 1e-9);  // 6 of grade removed to rounding
  // With a short wave on it, the wave stays (transmission 0.9987, chords below 1e-4)
  // away from the ends; at the ends the filtered profile is 0, as beyond them.
  worst = 0.0;
  for (double x = 20.0; x < wavy.x.back() - 20.0; x += 0.0123)
    worst = std::max(worst, std::abs(q.height(x) - 0.01 * std::sin(2 * kPi * x / 2.0)));
  EXPECT_LT(worst, 2e-4);
  EXPECT_NEAR(q.height(wavy.x.front()), 0.0, 1e-12);
  EXPECT_NEAR(q.height(wavy.x.back()), 0.0, 1e-12);
}


// ---- Gear tracks: what can be shared is built once ----------------------------------

TEST_F(Sampled, GearTracksShareTheGeneratedRoadButEachReadsItsOwnStreamedTable) {
  // Three gears (two at y = 10, one at −10) over an ISO 8608 road, a streamed table and a
  // bump that only y ≥ 0 sees. Profile::tracks builds the road once for all of them (its
  // blocks are then computed once, whichever gear asks first) and the streamed table for
  // each (its window follows one wheel); the heights are the bits of tracks built one
  // by one, the road's blocks being a pure function of their index.
  Iso8608Params road;
  road.seed = 8608;
  road.length = 400.0;  // metres (metre = 1): 18 blocks of 1024 grid intervals of 1/(16·2.83) m
  CosineBumpParams bump;
  bump.start = 120.0;
  bump.length = 3.0;
  bump.height = 0.02;
  std::vector<NamedFeature> features{{"road", road}, {"measured", streamed(write(roughCsv(20000)))}, {"bump", bump}};
  features[2].y_min = 0.0;
  const std::vector<double> ys{10.0, -10.0, 10.0};
  const std::vector<Profile> shared = Profile::tracks(features, ys);
  ASSERT_EQ(shared.size(), 3u);
  EXPECT_EQ(shared[0].features().size(), 3u);
  EXPECT_EQ(shared[1].features().size(), 2u);  // not the bump
  for (const Profile& t : shared) EXPECT_EQ(t.features()[0].get(), shared[0].features()[0].get());
  EXPECT_NE(shared[0].features()[1].get(), shared[2].features()[1].get());
  EXPECT_EQ(shared[0].features()[2].get(), shared[2].features()[2].get());
  // The gears 17.8 apart (the moonshot's wheelbase in metres), queried in turn as a
  // time history does.
  const double wheelbase = 17.78;
  std::vector<Profile> alone;
  for (double y : ys) alone.emplace_back(features, y);
  for (int i = 0; i <= 20000; ++i) {
    const double x = 0.02 * i;
    for (std::size_t t = 0; t < ys.size(); ++t) {
      const double xt = x - wheelbase * static_cast<double>(t % 2);
      const ProfileSample a = shared[t].evalOnPiece(xt, xt), b = alone[t].evalOnPiece(xt, xt);
      ASSERT_EQ(a.height, b.height) << "track " << t << " at " << xt;
      ASSERT_EQ(a.slope, b.slope) << "track " << t << " at " << xt;
    }
  }
  const auto* iso = dynamic_cast<const Iso8608*>(shared[0].features()[0].get());
  const auto* own = dynamic_cast<const Iso8608*>(alone[0].features()[0].get());
  ASSERT_NE(iso, nullptr);
  ASSERT_NE(own, nullptr);
  // One track alone computes each block it crosses once; the three together no more.
  std::printf("road blocks: %llu for the three tracks together, %llu for one alone\n",
              static_cast<unsigned long long>(iso->blocksComputed()), static_cast<unsigned long long>(own->blocksComputed()));
  EXPECT_EQ(iso->blocksComputed(), own->blocksComputed());
  EXPECT_GE(own->blocksComputed(), 18u);
}

}  // namespace
}  // namespace taxidyn::runway
