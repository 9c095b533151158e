// Ride quality and gear load factors in a run's summary: which channels the ride
// statistics follow, the load factors whether or not the tire force is an output, a
// checkpoint taken while an exceedance is under way, and no allocation in the loop.
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "support/run_helpers.hpp"
#include "taxidyn/run/checkpoint.hpp"
#include "taxidyn/run/driver.hpp"

using namespace taxidyn;

namespace {

// The reference vehicle with a pilot (fore of the nose gear's node, accelerations in g
// and in length/time², and w) and a cg point (mid-beam), over the AM-2 mat raised to
// 2.5 in: both points go beyond ±0.4 g some 17 times.
config::RunConfig rideConfig(std::vector<std::string> sets = {}) {
  std::ifstream f(taxidyn::testing::referenceConfigPath());
  std::stringstream text;
  text << f.rdbuf() << "\n[point.pilot]\nx = 100.0\ndx = -40.0\nquantities = [\"acc_g\", \"acc\", \"w\"]\n"
       << "\n[point.cg]\nx = 600.0\nquantities = [\"acc_g\"]\n";
  sets.insert(sets.begin(), "runway.mat.height=2.5");
  return config::parseConfig(text.str(), "ride.toml", sets);
}

int channel(const run::Simulation& sim, const std::string& name) {
  for (size_t c = 0; c < sim.channelNames().size(); ++c) {
    if (sim.channelNames()[c] == name) return static_cast<int>(c);
  }
  ADD_FAILURE() << "no channel " << name;
  return -1;
}

// The summary's JSON without the run facts, after a whole run.
std::string straightSummary(const run::Model& model) {
  run::Simulation sim(model);
  stream::Summary summary(sim.summaryLayout());
  sim.run({}, &summary);
  return summary.json("");
}

}  // namespace

TEST(Ride, TheLayoutFollowsTheChannelsInGAndEveryGearsTireForce) {
  const config::RunConfig cfg = rideConfig();
  const run::Model model = run::buildModel(cfg);
  const run::Simulation sim(model);
  const stream::SummaryLayout l = sim.summaryLayout();
  ASSERT_EQ(l.kinds.size(), sim.channelNames().size());
  std::vector<std::string> in_g;
  for (size_t c = 0; c < l.kinds.size(); ++c) {
    if (l.kinds[c] == stream::ChannelKind::AccelerationG) in_g.push_back(sim.channelNames()[c]);
  }
  // pilot.acc (length/time²) and pilot.w are not: the kind is the unit's, not the name's.
  EXPECT_EQ(in_g, (std::vector<std::string>{"cg.acc_g", "pilot.acc_g"}));
  EXPECT_EQ(l.ride_threshold, 0.4);  // the default
  EXPECT_EQ(l.gears, (std::vector<std::string>{"nose", "main"}));
  EXPECT_EQ(l.tire_columns, (std::vector<int>{2, 3}));  // block 1 (tire force) of the gear chunk
  EXPECT_EQ(l.static_tire_forces[0], taxidyn::testing::staticChannel(sim, "nose.tire_force"));
  EXPECT_EQ(l.static_tire_forces[1], taxidyn::testing::staticChannel(sim, "main.tire_force"));
  // Positions: the aircraft is its foremost gear (motion.start + X(t)); the main gear 700 behind.
  EXPECT_EQ(l.aircraft_position(2.0), cfg.motion.start + 2.0 * cfg.motion.speed);
  EXPECT_EQ(l.gear_position(1, 2.0), cfg.motion.start - 700.0 + 2.0 * cfg.motion.speed);
  EXPECT_EQ(rideConfig({"output.ride_threshold=0.25"}).output.ride_threshold, 0.25);
}

TEST(Ride, LoadFactorsAreTheTireForceExtremesWhetherOrNotTheTireForceIsAnOutput) {
  const run::Model model = run::buildModel(rideConfig());
  run::Simulation sim(model);
  stream::Summary summary(sim.summaryLayout());
  sim.run({}, &summary);
  ASSERT_EQ(summary.tires().size(), 2u);
  for (const char* gear : {"nose", "main"}) {
    // The tire force channel sees the same samples: the same extremes, bit for bit.
    const stream::ChannelStats& ch = summary.channels()[channel(sim, std::string(gear) + ".tire_force")];
    const stream::ChannelStats& t = summary.tires()[gear == std::string("nose") ? 0 : 1];
    EXPECT_EQ(t.max, ch.max) << gear;
    EXPECT_EQ(t.t_max, ch.t_max) << gear;
    EXPECT_EQ(t.min, ch.min) << gear;
    EXPECT_EQ(t.static_value, ch.static_value) << gear;
    EXPECT_GT(t.max / t.static_value, 1.2) << gear;  // the raised mat: a hard hit
  }
  // Without tire_force among the gear channels the load factors are the same numbers.
  const run::Model strut_only = run::buildModel(rideConfig({"output.gear_channels=[\"strut_force\"]"}));
  run::Simulation sim2(strut_only);
  for (const std::string& name : sim2.channelNames()) ASSERT_EQ(name.find("tire_force"), std::string::npos) << name;
  stream::Summary s2(sim2.summaryLayout());
  sim2.run({}, &s2);
  ASSERT_EQ(s2.tires().size(), 2u);
  for (size_t g = 0; g < 2; ++g) {
    EXPECT_EQ(s2.tires()[g].max, summary.tires()[g].max) << g;
    EXPECT_EQ(s2.tires()[g].t_max, summary.tires()[g].t_max) << g;
    EXPECT_EQ(s2.tires()[g].min, summary.tires()[g].min) << g;
    EXPECT_EQ(s2.tires()[g].t_min, summary.tires()[g].t_min) << g;
  }
  const std::string j = s2.json("");
  EXPECT_NE(j.find("\"load_factors\": {\n    \"nose\": {\"static_tire_force\": "), std::string::npos) << j;
}

TEST(Ride, ACheckpointTakenWhileAnExceedanceIsUnderWayResumesToTheSameSummary) {
  const run::Model model = run::buildModel(rideConfig());
  const std::string straight = straightSummary(model);
  ASSERT_NE(straight.find("\"count\": 1"), std::string::npos) << straight;  // exceedances there are
  const std::string path = ::testing::TempDir() + "/taxidyn_ride_test.ckpt";
  run::DriveOptions opt;
  opt.checkpoint = path;
  {
    // To the first window boundary with an exceedance under way (or more than one),
    // then a checkpoint, as the command line writes it.
    run::Simulation sim(model);
    stream::Summary summary(sim.summaryLayout());
    run::SimulationState st = sim.initialState();
    bool open = false;
    while (!sim.finished(st) && !open) {
      sim.advance(st, {}, &summary);
      for (const stream::Exceedances& e : summary.ride()) open = open || e.open();
    }
    ASSERT_TRUE(open) << "no window ended inside an exceedance";
    std::printf("checkpoint at t = %g with an exceedance under way\n", static_cast<double>(st.th.step) * sim.dt());
    run::checkpointNow(st, {}, &summary, opt);
  }
  const run::Checkpoint cp = run::readCheckpoint(path, opt.config_hash);
  std::filesystem::remove(path);
  run::Simulation sim(model);
  stream::Summary summary(sim.summaryLayout());
  ASSERT_EQ(cp.ride.size(), summary.ride().size());
  ASSERT_EQ(cp.tires.size(), summary.tires().size());
  summary.restore(cp.stats, cp.samples, cp.events, cp.ride, cp.tires, cp.correlated);
  run::SimulationState st = cp.state;
  while (!sim.finished(st)) sim.advance(st, {}, &summary);
  EXPECT_EQ(summary.json(""), straight);
}

TEST(Ride, TheSteadyStateLoopDoesNotAllocateWithRideStatisticsAndLoadFactors) {
  using taxidyn::testing::g_count;
  using taxidyn::testing::g_news;
  // The events go to a logger that drops them (spdlog formats them on the stack as for stderr).
  const auto prev = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("null", std::make_shared<spdlog::sinks::null_sink_st>()));
  for (const char* method : {"analysis.method=hybrid", "analysis.method=time-history"}) {
    const run::Model model = run::buildModel(rideConfig({method}));
    run::Simulation sim(model);
    stream::Summary summary(sim.summaryLayout());
    // Every (gear, kind) pair counted once before: a pair's first count is the one allocation.
    std::vector<stream::EventCount> zero;
    for (const auto& g : model.cfg.gears) {
      for (int k = 0; k < timehist::kEventKinds; ++k)
        zero.push_back({g.name, std::string(timehist::eventKindName(static_cast<timehist::EventKind>(k))), 0});
    }
    summary.restore(summary.channels(), 0, zero, summary.rideStates(), summary.tires());
    run::SimulationState st = sim.initialState();
    sim.advance(st, {}, &summary);
    g_news = 0;
    g_count = true;
    while (!sim.finished(st)) sim.advance(st, {}, &summary);
    g_count = false;
    EXPECT_EQ(g_news.load(), 0) << method;
    EXPECT_GT(summary.ride()[0].count(), 10) << method;
  }
  spdlog::set_default_logger(prev);
}
