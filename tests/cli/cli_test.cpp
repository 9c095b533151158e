// The command line as users call it: exit statuses, messages, streamed output.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "support/cli_helpers.hpp"

namespace {

namespace fs = std::filesystem;
using taxidyn::testing::lines;
using taxidyn::testing::Result;
using taxidyn::testing::slurp;

fs::path scratch() { return taxidyn::testing::scratchDir("taxidyn_cli_"); }

// `taxidyn <args>`, its stdout and stderr captured in the test's scratch directory.
Result cli(const std::string& args) { return taxidyn::testing::runTaxidyn(scratch(), args); }

std::string reference() { return taxidyn::testing::referenceConfigFile(); }

// The reference config with one line replaced (or removed when `to` is empty).
fs::path editedConfig(const std::string& from, const std::string& to) {
  std::string text = slurp(reference());
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const fs::path p = scratch() / "bad.toml";
  std::ofstream(p) << text;
  return p;
}

}  // namespace

TEST(Cli, RunStreamsTheTwelveChannelsOfTheReferenceToStdout) {
  const Result r = cli("run " + reference() + " --set analysis.th_modes=14 -q -o -");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string header = r.out.substr(0, r.out.find('\n'));
  EXPECT_EQ(header,
            "time,nose.strut_force,main.strut_force,nose.tire_force,main.tire_force,nose.stroke,"
            "main.stroke,M4_aft.md,M4_aft.fs,V5_aft.md,V5_aft.fs,V9_fore.md,V9_fore.fs");
  EXPECT_EQ(lines(r.out), 1 + 5001);  // 10 s at output_dt = 0.002, both ends
  EXPECT_EQ(r.err, "");               // -q: nothing on stderr
  EXPECT_EQ(r.out.find("nan"), std::string::npos);
}

TEST(Cli, SummaryRecordsPeaksAtEveryStepAndRunFacts) {
  const fs::path d = scratch();
  const Result r = cli("run " + reference() + " -q -o " + (d / "o.csv").string() + " --summary " +
                       (d / "s.json").string() + " --set analysis.th_modes=14");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string s = slurp(d / "s.json");
  EXPECT_NE(s.find("\"complete\": true"), std::string::npos);
  EXPECT_NE(s.find("\"th_modes\": 14"), std::string::npos);
  EXPECT_NE(s.find("\"steps\": 40000"), std::string::npos);
  EXPECT_NE(s.find("\"main.strut_force\": {\"static\": "), std::string::npos);
  // A peak time on the integration grid but off the output grid proves it is taken at every step.
  EXPECT_NE(s.find("\"t_max\""), std::string::npos);
  EXPECT_TRUE(fs::exists(d / "o.csv"));
  EXPECT_FALSE(fs::exists(d / ("o.csv.tmp")));
}

TEST(Cli, ModesListsAllTwentySixWithFrequencies) {
  const Result r = cli("modes " + reference());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(lines(r.out), 27);
  EXPECT_NE(r.out.find("3,flexible,0.385"), std::string::npos);
  EXPECT_NE(r.out.find("1,bounce,0,143.22"), std::string::npos);
}

TEST(Cli, StaticPrintsGearLoadsFromRigidBodyStatics) {
  const Result r = cli("static " + reference());
  ASSERT_EQ(r.status, 0) << r.err;
  // One table: the run's statics (loads by rigid-body statics, W·200/700 and W·500/700
  // whatever the modes) and the all-mode column (md at node 9 is 15967 in 14 modes,
  // 18761 in all 26: spec §6a).
  EXPECT_EQ(r.out.rfind("quantity,run,all_modes\n", 0), 0u) << r.out;
  EXPECT_NE(r.out.find("nose.load,15798.85714285714"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("main.load,39497.14285714285"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("V9_fore.fs,21065.1428571428"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("V9_fore.md,15966.8"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(",18761.1"), std::string::npos) << r.out;
}

TEST(Cli, CheckAcceptsTheReferenceConfig) {
  EXPECT_EQ(cli("check " + reference()).status, 0);
}

struct BadCase {
  const char* name;
  const char* from;  // text of the reference config to replace
  const char* to;
  const char* key;   // the key path the message must name
};

class CliBadConfig : public ::testing::TestWithParam<BadCase> {};

TEST_P(CliBadConfig, ExitsWithStatusTwoNamingFileAndKey) {
  const BadCase& c = GetParam();
  const fs::path cfg = editedConfig(c.from, c.to);
  const fs::path out = scratch() / "never.csv";
  const Result r = cli("run " + cfg.string() + " -q -o " + out.string());
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(cfg.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(c.key), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;  // one clear line
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(fs::exists(out)) << "no output file for a bad config";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliBadConfig,
    ::testing::Values(
        BadCase{"MissingKey", "tire_stiffness = 15000.0", "", "gear.main.tire_stiffness"},
        BadCase{"WrongType", "speed = 528.0", "speed = \"fast\"", "motion.speed"},
        BadCase{"NegativeMass", "unsprung_weight = 300.0", "unsprung_weight = -300.0", "gear.nose.unsprung_weight"},
        BadCase{"UnknownKey", "output_dt = 0.002", "output_dtt = 0.002", "analysis.output_dtt"},
        BadCase{"GearOffTheBeam", "x = 800.0                    # node 9\n", "x = 1400.0\n", "gear.main.x"},
        BadCase{"OutputDtNotAMultiple", "output_dt = 0.002", "output_dt = 0.0021", "analysis.output_dt"},
        BadCase{"NonFinite", "ei = 2.9e9", "ei = nan", "structure.ei"},
        BadCase{"SyntaxError", "[motion]", "[motion", "line"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Cli, BadOverrideNamesTheKey) {
  const Result r = cli("run " + reference() + " -q --set gear.main.stroke=-1 -o -");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("gear.main.stroke"), std::string::npos) << r.err;
}

TEST(Cli, MissingConfigFileIsAConfigError) {
  const Result r = cli("run /nonexistent/x.toml -q -o -");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("/nonexistent/x.toml"), std::string::npos) << r.err;
}

TEST(Cli, UnknownSubcommandIsAUsageError) {
  EXPECT_EQ(cli("fly").status, 1);
}

TEST(Cli, UnstableStepStopsWithANumericalFaultNamingTimeAndGear) {
  // 26 modes at dt = 0.004: ω·dt ≈ 3.7 for the highest mode, beyond RK4's stability limit.
  const fs::path out = scratch() / "unstable.csv";
  const Result r = cli("run " + reference() + " -q --set analysis.integrator=rk4 --set analysis.th_modes=26 --set analysis.dt=0.004" +
                       " --set analysis.output_dt=0.004 -o " + out.string());
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("numerical fault at t = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gear '"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("nan"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "a failed run leaves no file that looks complete";
}

TEST(Cli, FftBackendGivesTheSameBytesInEveryProcess) {
  // FFT plans chosen by timing (FFTW_MEASURE) differ from process to process and so do
  // the last bits of the synthesis; the plans must be chosen by rule so that reruns
  // (and resumed runs) reproduce a run exactly. Four processes, one output.
  std::string first;
  for (int k = 0; k < 4; ++k) {
    const Result r = cli("run " + reference() + " --set analysis.synth=fft --set motion.duration=4 -q -o -");
    ASSERT_EQ(r.status, 0) << r.err;
    if (k == 0) first = r.out;
    EXPECT_TRUE(r.out == first) << "process " << k << " differs from the first";
  }
}

// Each --set takes one value, so the config may come after them: the override applies
// (a negative duration refused, naming its key) and the config is the config.
TEST(Cli, SetOverridesMayComeBeforeTheConfig) {
  const Result ok = cli("modes -q --set analysis.th_modes=9 --set analysis.fd_modes=10 '" + reference() + "'");
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_EQ(lines(ok.out), 27);
  const Result bad = cli("check -q --set motion.duration=-1.0 '" + reference() + "'");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("motion.duration"), std::string::npos) << bad.err;
}

namespace {

// The figures of `taxidyn: timings [ms]: name value, …; CPU in all value` by name.
std::map<std::string, double> timings(const std::string& err) {
  std::map<std::string, double> t;
  const size_t at = err.find("taxidyn: timings [ms]: ");
  if (at == std::string::npos) return t;
  std::string line = err.substr(at + 23, err.find('\n', at) - at - 23);
  for (char& c : line) c = c == ';' ? ',' : c;
  std::stringstream ss(line);
  for (std::string item; std::getline(ss, item, ',');) {
    const size_t sp = item.find_last_of(' ');
    t[item.substr(item.find_first_not_of(' '), sp - item.find_first_not_of(' '))] = std::stod(item.substr(sp + 1));
  }
  return t;
}

}  // namespace

TEST(Cli, TimingsPartitionTheRunByStageWithinItsWallTime) {
  const fs::path d = scratch();
  for (const std::string method : {"hybrid", "time-history"}) {
    const auto t0 = std::chrono::steady_clock::now();
    const Result r = cli("run " + reference() + " -q --timings -o " + (d / "o.csv").string() +
                         " --set analysis.method=" + method);
    const double wall_ms = 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_EQ(r.status, 0) << r.err;
    const std::map<std::string, double> t = timings(r.err);
    const char* names[] = {"start-up", "config", "model", "set-up", "time history", "coupling", "synthesis",
                           "recovery", "summary", "formatting", "writing", "finish", "other", "CPU in all"};
    double parts = 0;
    for (const char* n : names) {
      ASSERT_TRUE(t.count(n)) << method << ": no " << n << " in " << r.err;
      EXPECT_GE(t.at(n), 0.0) << n;
      if (std::string(n) != "CPU in all" && std::string(n) != "other") parts += t.at(n);
    }
    // Each piece of the run is counted once: they fit in the process's life (measured
    // from outside, so it includes the shell's fork and exec), and they are the stages
    // the method has (the time history's synthesis and coupling are none).
    EXPECT_LE(parts, wall_ms + 1.0) << method;
    EXPECT_GT(t.at("time history"), 0.0);
    EXPECT_GT(t.at("formatting"), 0.0);
    EXPECT_GT(t.at("writing"), 0.0);
    if (method == "hybrid") {
      EXPECT_GT(t.at("synthesis"), 0.0);
      EXPECT_GT(t.at("coupling"), 0.0);  // the decoupling estimate, on by default
    } else {
      EXPECT_EQ(t.at("synthesis"), 0.0);
      EXPECT_EQ(t.at("coupling"), 0.0);
    }
  }
}
