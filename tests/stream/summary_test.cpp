// The summary's ride statistics and gear load factors, from hand-made chunks: what the
// JSON says, that a summary restored from its state mid-exceedance ends byte-identical,
// and that its update does not allocate.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "taxidyn/stream/summary.hpp"

using namespace taxidyn;
using stream::Chunk;

namespace {

constexpr double kDt = 0.25;  // a binary fraction: sample times n/4 exactly

// Channels: "w" (other), "pilot.acc_g" (acceleration in g); two gears whose tire forces
// sit in columns 2 and 3 of a four-column gear chunk.
stream::SummaryLayout layout() {
  stream::SummaryLayout l;
  l.names = {"w", "pilot.acc_g"};
  l.static_values = {1.0, 0.0};
  l.kinds = {stream::ChannelKind::Other, stream::ChannelKind::AccelerationG};
  l.ride_threshold = 0.4;
  l.aircraft_position = [](double t) { return 100.0 + 10.0 * t; };
  l.gears = {"nose", "main"};
  l.static_tire_forces = {1000.0, 0.0};  // the main gear off the ground at rest
  l.tire_columns = {2, 3};
  l.gear_position = [](int g, double t) { return 100.0 - 50.0 * g + 10.0 * t; };
  return l;
}

// The acceleration at sample n: 0 0.8 0 −0.6 −0.2 1 −1 0.2 0.5 (then 0.5 held).
double acc(long n) {
  const double a[] = {0, 0.8, 0.0, -0.6, -0.2, 1.0, -1.0, 0.2, 0.5};
  return a[std::min<long>(n, 8)];
}
// The nose tire force at sample n: 1000 but 1500 at n = 3 and 400 at n = 6.
double tire(long n) { return n == 3 ? 1500.0 : n == 6 ? 400.0 : 1000.0; }

// Samples [from, to) as a channel chunk and its gear chunk.
void chunks(long from, long to, Chunk& ch, Chunk& gear) {
  ch = Chunk(16, 2, kDt);
  gear = Chunk(16, 4, kDt);
  ch.first_step = gear.first_step = from;
  ch.rows = gear.rows = static_cast<int>(to - from);
  for (int i = 0; i < ch.rows; ++i) {
    ch.data(i, 0) = 1.0;
    ch.data(i, 1) = acc(from + i);
    gear.data(i, 2) = tire(from + i);
    gear.data(i, 3) = 0.0;
  }
}

std::string jsonOf(long cut) {
  stream::Summary s(layout());
  Chunk ch, gear;
  chunks(0, cut, ch, gear);
  s.update(ch, &gear);
  // As a checkpoint carries it into a fresh summary of the same layout.
  stream::Summary r(layout());
  r.restore(s.channels(), s.samples(), s.events(), s.rideStates(), s.tires(), s.correlated());
  chunks(cut, 9, ch, gear);
  r.update(ch, &gear);
  return r.json("");
}

}  // namespace

TEST(SummaryRide, ReportsEachExceedanceWithTimesPositionsAndPeaks) {
  stream::Summary s(layout());
  Chunk ch, gear;
  chunks(0, 9, ch, gear);
  s.update(ch, &gear);
  const std::string j = s.json("");
  // Samples 0.25 apart (t = n/4); the crossings of ±0.4 on the lines between them, as in
  // the counter's hand-made test with the times scaled by 1/4; x = 100 + 10 t.
  EXPECT_NE(j.find("\"ride\": {\"threshold\": 0.4, \"listed_at_most\": 1000, \"accelerations\": {\n"
                   "    \"pilot.acc_g\": {\"min\": -1, \"t_min\": 1.5, \"x_min\": 115, \"max\": 1, \"t_max\": 1.25, "
                   "\"x_max\": 112.5, \"count\": 5, \"count_above\": 3, \"count_below\": 2, \"time_beyond\": "),
            std::string::npos)
      << j;
  EXPECT_NE(j.find("\"listed\": 5, \"exceedances\": [\n"
                   "      {\"sign\": 1, \"t_start\": 0.125, \"t_end\": 0.375, \"x_start\": 101.25, \"x_end\": 103.75, "
                   "\"peak\": 0.8, \"t_peak\": 0.25, \"x_peak\": 102.5},"),
            std::string::npos)
      << j;
  // The last one is under way at the last sample.
  EXPECT_NE(j.find("\"peak\": 0.5, \"t_peak\": 2, \"x_peak\": 120, \"open\": true}\n    ]}"), std::string::npos) << j;
  // The other channel has no ride statistics.
  EXPECT_EQ(j.find("\"w\": {\"min\""), std::string::npos) << j;
  ASSERT_EQ(s.ride().size(), 1u);
  EXPECT_NEAR(s.ride()[0].timeBeyond(), 3.7666666666666667 / 4.0, 1e-12);
}

TEST(SummaryRide, LoadFactorsAreTireForceOverItsStaticValueWithTimeAndPlace) {
  stream::Summary s(layout());
  Chunk ch, gear;
  chunks(0, 9, ch, gear);
  s.update(ch, &gear);
  const std::string j = s.json("");
  // Nose: 1500/1000 at sample 3 (t = 0.75, x = 107.5), 400/1000 at sample 6 (t = 1.5, x = 115).
  EXPECT_NE(j.find("\"nose\": {\"static_tire_force\": 1000, \"max\": 1.5, \"t_max\": 0.75, \"x_max\": 107.5, "
                   "\"min\": 0.4, \"t_min\": 1.5, \"x_min\": 115}"),
            std::string::npos)
      << j;
  // Main: off the ground at rest, so no ratio; its position is its own (50 behind).
  EXPECT_NE(j.find("\"main\": {\"static_tire_force\": 0, \"max\": null, \"t_max\": 0, \"x_max\": 50, \"min\": null"),
            std::string::npos)
      << j;
}

TEST(SummaryRide, RestoredAtAnySampleEndsByteIdentical) {
  // Cut before, inside and between exceedances (cut 8: inside the one open at the end).
  const std::string whole = jsonOf(9);
  for (long cut = 0; cut <= 9; ++cut) EXPECT_EQ(jsonOf(cut), whole) << "cut at sample " << cut;
}

TEST(SummaryRide, AChunkWithoutGearsLeavesTheLoadFactorsAndALayoutWithoutKindsHasNoRide) {
  stream::Summary s(std::vector<std::string>{"a", "b"}, std::vector<double>{0.0, 0.0});
  Chunk ch, gear;
  chunks(0, 9, ch, gear);
  s.update(ch);
  const std::string j = s.json("");
  EXPECT_NE(j.find("\"accelerations\": {}},\n  \"load_factors\": {},\n  \"channel_order\": [\"a\", \"b\"]\n}\n"),
            std::string::npos)
      << j;
  EXPECT_TRUE(s.ride().empty());
}

TEST(SummaryRide, UpdateDoesNotAllocate) {
  using taxidyn::testing::g_count;
  using taxidyn::testing::g_news;
  stream::Summary s(layout());
  Chunk ch(16, 2, kDt), gear(16, 4, kDt);
  ch.rows = gear.rows = 16;
  g_news = 0;
  g_count = true;
  for (long w = 0; w < 2000; ++w) {  // 32000 samples, ~4000 exceedances: the list fills
    ch.first_step = gear.first_step = 16 * w;
    for (int i = 0; i < 16; ++i) {
      ch.data(i, 1) = std::sin(0.7 * static_cast<double>(16 * w + i));
      gear.data(i, 2) = 1000.0 + ch.data(i, 1);
    }
    s.update(ch, &gear);
  }
  g_count = false;
  EXPECT_EQ(g_news.load(), 0);
  EXPECT_GT(s.ride()[0].count(), 1000);
}

namespace {

// The correlated rows' test: "ramp" (0.5 n, rising at every sample), "osc" (a pattern of
// 10 samples whose max 5 and min -4 come twice in it, the amplitude stepping up every
// 30 samples: the extremes move in a few windows only, and each value of them is
// reached more than once) and "flat" (1 at every sample: its extremes at sample 0).
constexpr long kSamples = 200;
double ramp(long n) { return 0.5 * static_cast<double>(n); }
double osc(long n) {
  const double a[] = {0, 2, 5, 1, -3, -4, 2, 5, 0, -4};
  return a[n % 10] * static_cast<double>(1 + n / 30);
}
double value(int c, long n) { return c == 0 ? ramp(n) : c == 1 ? osc(n) : 1.0; }

stream::SummaryLayout correlatedLayout() {
  stream::SummaryLayout l;
  l.names = {"ramp", "osc", "flat"};
  l.static_values = {0.0, 0.0, 1.0};
  l.gears = {"nose", "main"};
  l.static_tire_forces = {1000.0, 2000.0};
  l.tire_columns = {0, 1};
  l.gear_position = [](int g, double t) { return 100.0 - 50.0 * g + 10.0 * t; };
  return l;
}

// The whole run fed in windows of `rows` rows (the last one shorter).
stream::Summary correlatedRun(int rows) {
  stream::Summary s(correlatedLayout());
  Chunk ch(64, 3, kDt), gear(64, 2, kDt);
  for (long from = 0; from < kSamples; from += rows) {
    ch.first_step = gear.first_step = from;
    ch.rows = gear.rows = static_cast<int>(std::min<long>(rows, kSamples - from));
    for (int i = 0; i < ch.rows; ++i) {
      for (int c = 0; c < 3; ++c) ch.data(i, c) = value(c, from + i);
      gear.data(i, 0) = 1000.0 + ramp(from + i);
      gear.data(i, 1) = 2000.0 - osc(from + i);
    }
    s.update(ch, &gear);
  }
  return s;
}

}  // namespace

TEST(SummaryCorrelated, TheValuesAtEachExtremeAreEveryChannelsAtItsFirstSample) {
  const stream::Summary s = correlatedRun(7);
  const stream::CorrelatedRows& r = s.correlated();
  ASSERT_EQ(r.channels, 3);
  ASSERT_EQ(r.gears, 2);
  // The extremes and the sample of each (the first of equal values): ramp 0 at 0 and
  // 99.5 at 199; osc (amplitude 7 from sample 180) 5·7 first at 182, −4·7 first at 185;
  // flat 1 at sample 0 for both.
  const long n_min[] = {0, 185, 0}, n_max[] = {199, 182, 0};
  const double v_min[] = {0.0, -28.0, 1.0}, v_max[] = {99.5, 35.0, 1.0};
  for (int c = 0; c < 3; ++c) {
    const stream::ChannelStats& st = s.channels()[c];
    EXPECT_EQ(st.min, v_min[c]) << st.name;
    EXPECT_EQ(st.max, v_max[c]) << st.name;
    EXPECT_EQ(st.t_min, kDt * static_cast<double>(n_min[c])) << st.name;
    EXPECT_EQ(st.t_max, kDt * static_cast<double>(n_max[c])) << st.name;
    for (int k = 0; k < 3; ++k) {
      // Exact: the numbers of that row, copied.
      EXPECT_EQ(r.valuesAtMin(c)[k], value(k, n_min[c])) << st.name << " min, channel " << k;
      EXPECT_EQ(r.valuesAtMax(c)[k], value(k, n_max[c])) << st.name << " max, channel " << k;
    }
    for (int g = 0; g < 2; ++g) {
      // x = 100 − 50 g + 10 t at the extreme's time (t = n/4: exact in binary).
      EXPECT_EQ(r.xAtMin(c)[g], 100.0 - 50.0 * g + 10.0 * st.t_min) << st.name << " gear " << g;
      EXPECT_EQ(r.xAtMax(c)[g], 100.0 - 50.0 * g + 10.0 * st.t_max) << st.name << " gear " << g;
    }
  }
  const std::string j = s.json("");
  EXPECT_NE(j.find("    \"ramp\": {\"static\": 0, \"min\": 0, \"t_min\": 0, \"max\": 99.5, \"t_max\": 49.75, "
                   "\"at_min\": {\"x\": {\"nose\": 100, \"main\": 50}, \"values\": [0, 0, 1]}, "
                   "\"at_max\": {\"x\": {\"nose\": 597.5, \"main\": 547.5}, \"values\": [99.5, -28, 1]}},\n"),
            std::string::npos)
      << j;
  EXPECT_NE(j.find("    \"osc\": {\"static\": 0, \"min\": -28, \"t_min\": 46.25, \"max\": 35, \"t_max\": 45.5, "
                   "\"at_min\": {\"x\": {\"nose\": 562.5, \"main\": 512.5}, \"values\": [92.5, -28, 1]}, "
                   "\"at_max\": {\"x\": {\"nose\": 555, \"main\": 505}, \"values\": [91, 35, 1]}},\n"),
            std::string::npos)
      << j;
  EXPECT_NE(j.find("\n  \"channel_order\": [\"ramp\", \"osc\", \"flat\"]\n}\n"), std::string::npos) << j;
}

TEST(SummaryCorrelated, WindowsOf1Or7Or64RowsGiveTheSameJson) {
  const std::string j1 = correlatedRun(1).json("");
  EXPECT_EQ(correlatedRun(7).json(""), j1);
  EXPECT_EQ(correlatedRun(64).json(""), j1);
  EXPECT_NE(j1.find("\"values\": [99.5, -28, 1]"), std::string::npos) << j1;
}

TEST(SummaryCorrelated, RestoredAtAWindowBoundaryEndsByteIdentical) {
  const std::string whole = correlatedRun(64).json("");
  for (long cut : {1L, 64L, 150L, 190L}) {
    // The first `cut` samples, then a fresh summary restored from its state for the rest.
    stream::Summary s(correlatedLayout());
    stream::Summary r(correlatedLayout());
    Chunk ch(kSamples, 3, kDt), gear(kSamples, 2, kDt);
    auto feed = [&](stream::Summary& to, long from, long to_n) {
      ch.first_step = gear.first_step = from;
      ch.rows = gear.rows = static_cast<int>(to_n - from);
      for (int i = 0; i < ch.rows; ++i) {
        for (int c = 0; c < 3; ++c) ch.data(i, c) = value(c, from + i);
        gear.data(i, 0) = 1000.0 + ramp(from + i);
        gear.data(i, 1) = 2000.0 - osc(from + i);
      }
      to.update(ch, &gear);
    };
    feed(s, 0, cut);
    r.restore(s.channels(), s.samples(), s.events(), s.rideStates(), s.tires(), s.correlated());
    feed(r, cut, kSamples);
    EXPECT_EQ(r.json(""), whole) << "cut at sample " << cut;
  }
}

TEST(SummaryCorrelated, UpdateWithEveryChannelRisingDoesNotAllocate) {
  using taxidyn::testing::g_count;
  using taxidyn::testing::g_news;
  // Every channel's max moves in every window: the rows are copied at each update.
  stream::Summary s(correlatedLayout());
  Chunk ch(16, 3, kDt), gear(16, 2, kDt);
  ch.rows = gear.rows = 16;
  g_news = 0;
  g_count = true;
  for (long w = 0; w < 500; ++w) {
    ch.first_step = gear.first_step = 16 * w;
    for (int i = 0; i < 16; ++i) {
      for (int c = 0; c < 3; ++c) ch.data(i, c) = static_cast<double>(16 * w + i + c);
    }
    s.update(ch, &gear);
  }
  g_count = false;
  EXPECT_EQ(g_news.load(), 0);
  EXPECT_EQ(s.correlated().valuesAtMax(0)[2], 16.0 * 500 - 1 + 2);  // the last sample's
}
