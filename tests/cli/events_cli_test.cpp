// Events on the command line: warnings on stderr, counts in the summary, and
// analysis.stop_on ending a run like a numerical fault (exit 3, FILE.partial kept).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "support/cli_helpers.hpp"

namespace {

namespace fs = std::filesystem;
using taxidyn::testing::Result;
using taxidyn::testing::slurp;

fs::path scratch() { return taxidyn::testing::scratchDir("taxidyn_events_"); }
Result cli(const std::string& args) { return taxidyn::testing::runTaxidyn(scratch(), args); }

// The reference vehicle over a mat 40 in long with 1 in ramps and 8 in high: each strut
// goes onto its bottoming stop once.
std::string highMat() {
  return taxidyn::testing::referenceConfigFile() +
         " --set runway.mat.length=40.0 --set runway.mat.ramp=1.0 --set runway.mat.height=8.0 --set motion.duration=4.5";
}

// Occurrences of `what` in `s`.
int occurrences(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(CliEvents, EventsAreWarningsOnStderrAndCountedInTheSummary) {
  const fs::path d = scratch();
  const Result r = cli("run " + highMat() + " -q -o " + (d / "o.csv").string() + " --summary " + (d / "o.json").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(occurrences(r.err, "warning: event: t = "), occurrences(r.err, "\n")) << r.err;  // -q: only the events
  EXPECT_EQ(occurrences(r.err, "gear nose: strut bottoming (stroke 10.0"), 1) << r.err;
  EXPECT_EQ(occurrences(r.err, "gear main: strut bottoming (stroke 10.0"), 1) << r.err;
  const std::string summary = slurp(d / "o.json");
  EXPECT_NE(summary.find("\"nose.strut_bottoming\": 1"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"main.strut_bottoming\": 1"), std::string::npos) << summary;
  EXPECT_EQ(occurrences(summary, "\"nose.tire_liftoff\": "), occurrences(r.err, "gear nose: tire liftoff")) << summary;
  EXPECT_TRUE(fs::exists(d / "o.csv"));
}

TEST(CliEvents, StopOnEndsTheRunWithExit3AndKeepsThePartialFile) {
  const fs::path d = scratch();
  const Result r = cli("run " + highMat() + " --set 'analysis.stop_on=[\"strut_bottoming\"]' -q -o " +
                       (d / "o.csv").string() + " --summary " + (d / "o.json").string());
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("numerical fault at t = 2.429"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gear 'nose': strut bottoming"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "o.csv"));
  EXPECT_TRUE(fs::exists(d / "o.csv.partial"));
  const std::string summary = slurp(d / "o.json");
  EXPECT_NE(summary.find("\"complete\": false"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"nose.strut_bottoming\": 1"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("main.strut_bottoming"), std::string::npos) << summary;  // at 3.75 s, after the stop
}

TEST(CliEvents, StaticStrokeNearTheStopIsAnEventOfRunCheckAndStatic) {
  const fs::path d = scratch();
  const std::string cfg = taxidyn::testing::referenceConfigFile() + " --set gear.nose.air_volume=170.0";
  for (const std::string& cmd : {"check " + cfg, "static " + cfg,
                                "run " + cfg + " --set motion.duration=0.1 -o " + (d / "o.csv").string() +
                                    " --summary " + (d / "o.json").string()}) {
    const Result r = cli(cmd);
    ASSERT_EQ(r.status, 0) << cmd << "\n" << r.err;
    EXPECT_EQ(occurrences(r.err, "warning: event: t = 0: gear nose: static stroke 9.6"), 1) << cmd << "\n" << r.err;
  }
  EXPECT_NE(slurp(d / "o.json").find("\"nose.static_stroke\": 1"), std::string::npos) << slurp(d / "o.json");
}
