// Events of a run (strut bottoming and top-out, tire liftoff and touchdown, a wheel off
// a tabulated profile, a static stroke near the stop): logged at the step where they
// happen, counted in the summary, carried by checkpoints, and a stop when asked.
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "support/run_helpers.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/run/checkpoint.hpp"
#include "taxidyn/run/driver.hpp"

using namespace taxidyn;
using taxidyn::testing::MemorySink;

namespace {

constexpr double kDt = 0.00025;  // the reference config's step [s]

// One "event: t = …: gear …: …" line of the log.
struct Logged {
  double t;
  std::string gear;
  std::string kind;  // as the summary names it
  std::string text;
};

// The summary's name of an event from its description in the log.
std::string kindOf(const std::string& text) {
  const std::pair<const char*, const char*> names[] = {
      {"strut bottoming", "strut_bottoming"}, {"top-out", "top_out"},         {"tire liftoff", "tire_liftoff"},
      {"tire touchdown", "tire_touchdown"},   {"off profile", "off_profile"}, {"static stroke", "static_stroke"}};
  for (const auto& [prefix, name] : names) {
    if (text.rfind(prefix, 0) == 0) return name;
  }
  return "?";
}

// Routes spdlog's default logger into a string for the life of the object.
class LogCapture {
 public:
  LogCapture() : prev_(spdlog::default_logger()) {
    auto logger = std::make_shared<spdlog::logger>("events_test", std::make_shared<spdlog::sinks::ostream_sink_st>(os_));
    logger->set_pattern("%v");
    spdlog::set_default_logger(logger);
  }
  ~LogCapture() { spdlog::set_default_logger(prev_); }
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;

  std::vector<Logged> events() const {
    std::vector<Logged> out;
    std::istringstream in(os_.str());
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("event: t = ", 0) != 0) continue;
      const size_t colon = line.find(": gear ", 11);
      const size_t rest = line.find(": ", colon + 7);
      Logged e{std::stod(line.substr(11, colon - 11)), line.substr(colon + 7, rest - colon - 7), "", line.substr(rest + 2)};
      e.kind = kindOf(e.text);
      out.push_back(e);
    }
    return out;
  }

 private:
  std::ostringstream os_;
  std::shared_ptr<spdlog::logger> prev_;
};

// What a run left: its rows, its logged events, the summary's counts.
struct RunResult {
  MemorySink out;
  std::vector<Logged> log;
  std::vector<stream::EventCount> counts;

  std::vector<double> logged(const std::string& gear, const std::string& kind) const {
    std::vector<double> t;
    for (const Logged& e : log) {
      if (e.gear == gear && e.kind == kind) t.push_back(e.t);
    }
    return t;
  }
  long count(const std::string& gear, const std::string& kind) const {
    for (const stream::EventCount& c : counts) {
      if (c.gear == gear && c.kind == kind) return c.count;
    }
    return 0;
  }
  // Times of the samples at which `channel` enters a state (`inside`) it was not in at
  // the sample before.
  template <class Inside>
  std::vector<double> entries(const std::string& channel, Inside inside) const {
    const int c = out.column(channel);
    EXPECT_GT(c, 0) << channel;
    std::vector<double> t;
    for (size_t i = 1; i < out.rows.size(); ++i) {
      if (!inside(out.rows[i - 1][c]) && inside(out.rows[i][c])) t.push_back(out.rows[i][0]);
    }
    return t;
  }
};

RunResult runCase(const config::RunConfig& cfg) {
  const run::Model model = run::buildModel(cfg);
  run::Simulation sim(model);
  stream::Summary summary(sim.channelNames(), sim.staticValues());
  RunResult r;
  LogCapture cap;
  sim.run({&r.out}, &summary);
  r.log = cap.events();
  r.counts = summary.events();
  return r;
}

// The reference vehicle over a short, high mat (40 in long, 1 in ramps): a hand-made
// hard hit, every sample written.
config::RunConfig shortMat(double height, const std::string& integrator, double duration) {
  return taxidyn::testing::referenceConfig(
      {"runway.mat.length=40.0", "runway.mat.ramp=1.0", "runway.mat.height=" + std::to_string(height),
       "analysis.output_dt=0.00025", "analysis.integrator=" + integrator, "motion.duration=" + std::to_string(duration)});
}

std::string referenceText() {
  std::ifstream f(taxidyn::testing::referenceConfigPath());
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The reference config with more runway features (TOML tables) and overrides.
config::RunConfig withRunway(const std::string& tables, std::vector<std::string> sets) {
  sets.push_back("analysis.output_dt=0.00025");
  return config::parseConfig(referenceText() + "\n" + tables, taxidyn::testing::referenceConfigPath(), sets);
}

// A 4 in drop at X = 600 in: the nose wheel (static deflection 2.68 in) leaves the ground there.
const char* kDrop = "[runway.drop]\ntype = \"step\"\nstart = 600.0\nheight = -4.0\n";
constexpr double kDropTime = 600.0 / 528.0;  // the nose wheel reaches the drop [s]

// The entry samples of every watched state of both gears, against the summary's counts
// and the logged times: an event lies in the sample interval before the sample where it
// shows, (t − dt, t] (plus the log's 7 digits). RK4's steps are those intervals; Dopri5
// finds it on its step's dense output, which the samples come from.
void expectCountsMatchTheOutput(const RunResult& r, const std::string& label) {
  for (const char* g : {"nose", "main"}) {
    const std::string gear = g;
    struct Watched {
      const char* kind;
      std::string channel;
      bool (*inside)(double);
    };
    const Watched watched[] = {
        {"strut_bottoming", gear + ".stroke", [](double s) { return s > 10.0; }},
        {"top_out", gear + ".stroke", [](double s) { return s < 0.0; }},
        {"tire_liftoff", gear + ".tire_force", [](double f) { return !(f > 0.0); }},
        {"tire_touchdown", gear + ".tire_force", [](double f) { return f > 0.0; }},
    };
    for (const Watched& w : watched) {
      const std::vector<double> seen = r.entries(w.channel, w.inside);
      const std::vector<double> logged = r.logged(gear, w.kind);
      EXPECT_EQ(r.count(gear, w.kind), static_cast<long>(seen.size())) << label << " " << gear << "." << w.kind;
      ASSERT_EQ(logged.size(), seen.size()) << label << " " << gear << "." << w.kind;
      for (size_t k = 0; k < seen.size(); ++k) {
        EXPECT_GT(logged[k], seen[k] - kDt - 1e-6) << label << " " << gear << "." << w.kind << " #" << k;
        EXPECT_LE(logged[k], seen[k] + 1e-6) << label << " " << gear << "." << w.kind << " #" << k;
      }
    }
  }
}

TEST(Events, BottomingIsLoggedAtTheFirstSampleBeyondTheStroke) {
  // An 8 in mat: each strut goes onto its bottoming stop once (stroke 10.07 of 10 at the nose).
  for (const char* integrator : {"rk4", "dopri5"}) {
    const RunResult r = runCase(shortMat(8.0, integrator, 4.5));
    const std::vector<double> logged = r.logged("nose", "strut_bottoming");
    const std::vector<double> seen = r.entries("nose.stroke", [](double s) { return s > 10.0; });
    ASSERT_EQ(logged.size(), 1u) << integrator;
    ASSERT_EQ(seen.size(), 1u) << integrator;
    std::printf("%s: nose bottoming logged at %.7g s, first sample beyond the stroke %.7g s\n", integrator, logged[0],
                seen[0]);
    EXPECT_NEAR(logged[0], seen[0], kDt) << integrator;  // located within the step before the sample
    EXPECT_LE(logged[0], seen[0] + 1e-6) << integrator;  // and not after it (the log's 7 digits)
    EXPECT_EQ(r.count("nose", "strut_bottoming"), 1) << integrator;
    EXPECT_EQ(r.count("main", "strut_bottoming"), 1) << integrator;
    expectCountsMatchTheOutput(r, integrator);
  }
}

TEST(Events, CountsEqualTheCrossingsInTheOutputWhenAStrutChattersOnItsStops) {
  // A 15 in mat: the struts bounce on both stops and the wheels leave the ground, again and again.
  for (const char* integrator : {"rk4", "dopri5"}) {
    const RunResult r = runCase(shortMat(15.0, integrator, 6.0));
    EXPECT_GE(r.count("nose", "strut_bottoming"), 5) << integrator;
    EXPECT_GE(r.count("nose", "top_out"), 5) << integrator;
    EXPECT_GE(r.count("main", "tire_liftoff"), 1) << integrator;
    std::printf("%s: %zu events logged\n", integrator, r.log.size());
    expectCountsMatchTheOutput(r, integrator);
  }
}

TEST(Events, TireLiftsOffAtADropAndTouchesDownAgain) {
  for (const char* integrator : {"rk4", "dopri5"}) {
    const RunResult r = runCase(withRunway(kDrop, {"analysis.integrator=" + std::string(integrator), "motion.duration=2.0"}));
    const std::vector<double> off = r.logged("nose", "tire_liftoff");
    ASSERT_EQ(off.size(), 1u) << integrator;
    std::printf("%s: nose liftoff at %.7g s (drop reached at %.7g s)\n", integrator, off[0], kDropTime);
    // RK4: in the step that starts at the drop (linear location); Dopri5: on its dense
    // output, at the drop itself (the log's 7 digits).
    EXPECT_NEAR(off[0], kDropTime, std::string(integrator) == "rk4" ? kDt : 1e-6) << integrator;
    EXPECT_GE(off[0], kDropTime - 1e-6) << integrator;
    EXPECT_EQ(r.count("nose", "tire_liftoff"), 1) << integrator;
    EXPECT_EQ(r.count("nose", "tire_touchdown"), 1) << integrator;
    EXPECT_EQ(r.count("main", "tire_liftoff"), 0) << integrator;  // the main gear reaches the drop at 2.46 s
    expectCountsMatchTheOutput(r, integrator);
  }
}

TEST(Events, StopOnEndsTheRunWithANumericalErrorAtTheEventsTime) {
  const RunResult free = runCase(withRunway(kDrop, {"motion.duration=2.0"}));
  ASSERT_EQ(free.logged("nose", "tire_liftoff").size(), 1u);
  const double t_event = free.logged("nose", "tire_liftoff")[0];

  const config::RunConfig cfg = withRunway(kDrop, {"motion.duration=2.0", "analysis.stop_on=[\"tire_liftoff\"]"});
  ASSERT_EQ(cfg.analysis.stop_on.size(), 1u);
  const run::Model model = run::buildModel(cfg);
  run::Simulation sim(model);
  stream::Summary summary(sim.channelNames(), sim.staticValues());
  MemorySink sink;
  LogCapture cap;
  try {
    sim.run({&sink}, &summary);
    FAIL() << "expected a NumericalError at the liftoff";
  } catch (const NumericalError& e) {
    EXPECT_EQ(e.gear(), "nose");
    EXPECT_NEAR(e.time(), t_event, 1e-6);  // the free run's logged time (7 digits)
    EXPECT_NEAR(e.time(), kDropTime, kDt);
    EXPECT_NE(std::string(e.what()).find("analysis.stop_on"), std::string::npos) << e.what();
  }
  // The window of the event is not written: whole windows before it only.
  ASSERT_FALSE(sink.rows.empty());
  EXPECT_LT(sink.rows.back()[0], t_event);
  EXPECT_EQ(sink.rows.size() % static_cast<size_t>(sim.window()), 0u);
  EXPECT_EQ(cap.events().size(), 1u);  // the event that stopped it was logged
  ASSERT_EQ(summary.events().size(), 1u);
  EXPECT_EQ(summary.events()[0].count, 1);

  // A strut onto its stop, by the same key.
  const config::RunConfig mat = taxidyn::testing::referenceConfig(
      {"runway.mat.length=40.0", "runway.mat.ramp=1.0", "runway.mat.height=8.0", "analysis.stop_on=[\"strut_bottoming\"]"});
  const run::Model m2 = run::buildModel(mat);
  run::Simulation sim2(m2);
  MemorySink sink2;
  const RunResult free2 = runCase(shortMat(8.0, "dopri5", 4.5));
  try {
    sim2.run({&sink2}, nullptr);
    FAIL() << "expected a NumericalError at the bottoming";
  } catch (const NumericalError& e) {
    EXPECT_EQ(e.gear(), "nose");
    EXPECT_NEAR(e.time(), free2.logged("nose", "strut_bottoming").at(0), 1e-6);
  }
}

TEST(Events, TheReferenceRunReportsNone) {
  const RunResult r = runCase(taxidyn::testing::referenceConfig());
  EXPECT_EQ(r.log.size(), 0u);
  EXPECT_EQ(r.counts.size(), 0u);
  EXPECT_EQ(r.out.rows.size(), 5001u);
}

TEST(Events, AWheelRunsOffTheEndOfATabulatedProfile) {
  const std::filesystem::path csv = std::filesystem::path(::testing::TempDir()) / "taxidyn_events_table.csv";
  {
    std::ofstream f(csv);
    f << "distance,elevation\n0,0\n500,0.25\n1000,0\n";
  }
  const std::string table = "[runway.survey]\ntype = \"table\"\nfile = \"" + csv.string() + "\"\noffset = 100.0\n";
  const RunResult r = runCase(withRunway(table, {"motion.duration=3.5"}));
  // Its last point is at X = 1100: the nose (X_0 = 0) and the main (X_0 = −700) at V = 528.
  const std::vector<double> nose = r.logged("nose", "off_profile"), main = r.logged("main", "off_profile");
  ASSERT_EQ(nose.size(), 1u);
  ASSERT_EQ(main.size(), 1u);
  EXPECT_NEAR(nose[0], 1100.0 / 528.0, 1e-6);  // exact in the engine; the log's 7 digits here
  EXPECT_NEAR(main[0], 1800.0 / 528.0, 1e-6);
  EXPECT_EQ(r.count("nose", "off_profile"), 1);
  EXPECT_EQ(r.count("main", "off_profile"), 1);
  EXPECT_EQ(r.log.size(), 2u);  // nothing else happens on so gentle a profile
  std::filesystem::remove(csv);
}

TEST(Events, AStaticStrokeAboveNinetyPercentIsAnEventAtTimeZero) {
  // V_0 = 170 in³ puts the nose's static stroke at 9.6 of its 10 in.
  const config::RunConfig cfg = taxidyn::testing::referenceConfig({"gear.nose.air_volume=170.0", "motion.duration=0.5"});
  const run::Model model = run::buildModel(cfg);
  const double s0 = model.statics.gears[0].stroke;
  ASSERT_GT(s0, 9.0);
  const RunResult r = runCase(cfg);
  ASSERT_EQ(r.log.size(), 1u);
  EXPECT_EQ(r.log[0].t, 0.0);
  EXPECT_EQ(r.log[0].gear, "nose");
  EXPECT_EQ(r.log[0].kind, "static_stroke");
  double logged_stroke = 0;
  ASSERT_EQ(std::sscanf(r.log[0].text.c_str(), "static stroke %lf", &logged_stroke), 1) << r.log[0].text;
  EXPECT_NEAR(logged_stroke, s0, 1e-4);  // 6 significant digits
  EXPECT_EQ(r.count("nose", "static_stroke"), 1);
}

TEST(Events, CheckpointCarriesTheEventCounts) {
  const config::RunConfig cfg = shortMat(15.0, "dopri5", 6.0);
  const RunResult straight = runCase(cfg);
  ASSERT_GT(straight.log.size(), 20u);

  const run::Model model = run::buildModel(cfg);
  const std::string path = ::testing::TempDir() + "/taxidyn_events.ckpt";
  run::DriveOptions opt;
  opt.checkpoint = path;
  size_t logged_before = 0;
  {
    // Up to t = 3 s (past the nose's hits), then a checkpoint.
    run::Simulation sim(model);
    stream::Summary summary(sim.channelNames(), sim.staticValues());
    LogCapture cap;
    run::SimulationState st = sim.initialState();
    while (static_cast<double>(st.th.step) * kDt < 3.0) sim.advance(st, {}, &summary);
    ASSERT_GT(summary.events().size(), 0u);
    run::checkpointNow(st, {}, &summary, opt);
    logged_before = cap.events().size();
  }
  const run::Checkpoint cp = run::readCheckpoint(path, opt.config_hash);
  run::Simulation sim(model);
  stream::Summary summary(sim.channelNames(), sim.staticValues());
  summary.restore(cp.stats, cp.samples, cp.events);
  run::SimulationState st = cp.state;
  LogCapture cap;
  while (!sim.finished(st)) sim.advance(st, {}, &summary);
  std::filesystem::remove(path);
  ASSERT_EQ(summary.events().size(), straight.counts.size());
  for (size_t k = 0; k < straight.counts.size(); ++k) {
    EXPECT_EQ(summary.events()[k].gear, straight.counts[k].gear);
    EXPECT_EQ(summary.events()[k].kind, straight.counts[k].kind);
    EXPECT_EQ(summary.events()[k].count, straight.counts[k].count) << straight.counts[k].kind;
  }
  // The resumed part logs only what the first did not: together, the straight run's events.
  EXPECT_GT(cap.events().size(), 0u);
  EXPECT_EQ(logged_before + cap.events().size(), straight.log.size());
}

TEST(Events, StopOnIsValidatedLikeTheOtherEnumLists) {
  const config::RunConfig all = taxidyn::testing::referenceConfig(
      {"analysis.stop_on=[\"off_profile\", \"strut_bottoming\", \"top_out\", \"tire_touchdown\", \"tire_liftoff\"]"});
  ASSERT_EQ(all.analysis.stop_on.size(), 5u);
  EXPECT_EQ(all.analysis.stop_on.front(), timehist::EventKind::StrutBottoming);  // in kind order
  EXPECT_EQ(all.analysis.stop_on.back(), timehist::EventKind::OffProfile);
  EXPECT_EQ(taxidyn::testing::referenceConfig().analysis.stop_on.size(), 0u);  // default: none
  const std::pair<const char*, const char*> bad[] = {
      {"analysis.stop_on=[\"strut_bottoming\", \"bottoming\"]", "analysis.stop_on[1]"},
      {"analysis.stop_on=[\"top_out\", \"top_out\"]", "analysis.stop_on[1]"},
      {"analysis.stop_on=[\"static_stroke\"]", "analysis.stop_on[0]"},
      {"analysis.stop_on=\"top_out\"", "analysis.stop_on"},
  };
  for (const auto& [set, key] : bad) {
    try {
      taxidyn::testing::referenceConfig({set});
      ADD_FAILURE() << set << ": expected a ConfigError";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("\"tire_liftoff\""), std::string::npos) << e.what();
    }
  }
}

TEST(Events, SteadyStateLoopDoesNotAllocateWhileReportingEvents) {
  using taxidyn::testing::g_count;
  using taxidyn::testing::g_news;
  // Logged to a sink that drops them: spdlog formats into its stack buffer as for stderr.
  const auto prev = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("null", std::make_shared<spdlog::sinks::null_sink_st>()));
  struct Case {
    config::RunConfig cfg;
    const char* label;
  };
  const Case cases[] = {
      {shortMat(15.0, "dopri5", 6.0), "15 in mat, dopri5"},
      {shortMat(15.0, "rk4", 6.0), "15 in mat, rk4"},
      {taxidyn::testing::referenceConfig({"analysis.stop_on=[\"strut_bottoming\", \"tire_liftoff\"]"}), "reference"},
  };
  for (const Case& c : cases) {
    const run::Model model = run::buildModel(c.cfg);
    run::Simulation sim(model);
    stream::Summary summary(sim.channelNames(), sim.staticValues());
    // Every (gear, kind) pair counted once before: a pair's first count is the one allocation.
    std::vector<stream::EventCount> zero;
    for (const auto& g : c.cfg.gears) {
      for (int k = 0; k < timehist::kEventKinds; ++k)
        zero.push_back({g.name, std::string(timehist::eventKindName(static_cast<timehist::EventKind>(k))), 0});
    }
    summary.restore(summary.channels(), 0, zero);
    MemorySink first;
    run::SimulationState st = sim.initialState();
    sim.advance(st, {&first}, &summary);
    g_news = 0;
    g_count = true;
    while (!sim.finished(st)) sim.advance(st, {}, &summary);
    g_count = false;
    EXPECT_EQ(g_news.load(), 0) << c.label;
    long events = 0;
    for (const stream::EventCount& e : summary.events()) events += e.count;
    std::printf("%s: %ld events, %ld allocations\n", c.label, events, g_news.load());
    if (c.cfg.analysis.stop_on.empty()) EXPECT_GT(events, 20) << c.label;
    else EXPECT_EQ(events, 0) << c.label;
  }
  spdlog::set_default_logger(prev);
}

}  // namespace
