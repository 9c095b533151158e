// taxidyn sweep: its cases are the single runs with the same overrides, byte for byte;
// a sweep killed anywhere and run again gives the uninterrupted sweep's table; bad
// sweeps are refused before anything runs; a failing case does not stop the others.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/cli_helpers.hpp"
#include "support/config_text.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/config/config.hpp"
#include "taxidyn/config/sweep.hpp"
#include "taxidyn/run/simulation.hpp"

namespace fs = std::filesystem;
using taxidyn::testing::Result;
using taxidyn::testing::runTaxidyn;
using taxidyn::testing::scratchDir;
using taxidyn::testing::slurp;

namespace {

std::string reference() { return taxidyn::testing::referenceConfigFile(); }

// A 3 × 3 sweep of the reference vehicle over speed and weight, 2 s runs.
std::string sweepText(const std::string& extra = "") {
  return "base = \"" + reference() + "\"\noutput = \"out\"\nset = { \"motion.duration\" = 2.0 }\n" + extra +
         "\n[[axis]]\nkey = \"motion.speed\"\nrange = { from = 600.0, to = 1000.0, count = 3 }\n"
         "\n[[axis]]\nname = \"weight\"\nscale = [\"structure.weight\"]\nvalues = [0.9, 1.0, 1.1]\n";
}

fs::path writeSweep(const fs::path& dir, const std::string& text, const std::string& name = "sweep.toml") {
  std::ofstream(dir / name) << text;
  return dir / name;
}

nlohmann::json readJson(const fs::path& p) { return nlohmann::json::parse(slurp(p)); }

}  // namespace

// Each case's history and summary are byte-identical to `taxidyn run` of the base with
// the case's overrides (taken from sweep.json; the run's facts kept apart, as the
// sweep keeps them); the weight axis scaled the base's 55296 lbf.
TEST(Sweep, ThreeByThreeCasesAreTheSingleRunsByteForByte) {
  const fs::path dir = scratchDir("sweep_");
  const fs::path file = writeSweep(dir, sweepText());
  const Result r = runTaxidyn(dir, "sweep -q '" + file.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json m = readJson(dir / "out" / "sweep.json");
  ASSERT_EQ(m["cases"].size(), 9u);
  EXPECT_EQ(m["cases"][4]["overrides"][2], "structure.weight=55296.0");
  EXPECT_EQ(m["cases"][8]["overrides"][2], "structure.weight=" + taxidyn::shortest(55296.0 * 1.1));
  for (const auto& c : m["cases"]) {
    const std::string id = c["id"];
    std::string sets;
    for (const auto& s : c["overrides"]) sets += " --set '" + s.get<std::string>() + "'";
    const fs::path one = dir / ("single-" + id);
    fs::create_directories(one);
    const Result s = runTaxidyn(one, "run -q '" + reference() + "'" + sets + " -o '" + (one / "h.csv").string() +
                                         "' --summary '" + (one / "s.json").string() + "' --facts '" +
                                         (one / "f.json").string() + "'");
    ASSERT_EQ(s.status, 0) << s.err;
    const fs::path cd = dir / "out" / "cases" / id;
    EXPECT_TRUE(slurp(one / "h.csv") == slurp(cd / "history.csv")) << id << ": history differs";
    EXPECT_TRUE(slurp(one / "s.json") == slurp(cd / "summary.json")) << id << ": summary differs";
  }
  // The table: 9 cases × channels × {max, min} rows, and the envelope's max is the
  // largest of the cases' maxima.
  const nlohmann::json p = readJson(dir / "out" / "peaks.json");
  EXPECT_EQ(p["done"], 9);
  const std::string ch = p["channels"][0];
  double largest = -1e300;
  std::string at;
  for (const auto& c : p["cases"]) {
    if (c["peaks"][ch]["max"].get<double>() > largest) {
      largest = c["peaks"][ch]["max"];
      at = c["id"];
    }
  }
  EXPECT_EQ(p["envelope"][ch]["max"].get<double>(), largest);
  EXPECT_EQ(p["envelope"][ch]["max_case"], at);
  EXPECT_EQ(taxidyn::testing::lines(slurp(dir / "out" / "peaks.csv")), 1 + 9 * 2 * static_cast<int>(p["channels"].size()));
  // The correlated loads are the case summary's: at each channel's max and min, every
  // channel's value and each gear's position at that step, exactly.
  for (const auto& c : p["cases"]) {
    const nlohmann::json sum = readJson(dir / "out" / "cases" / c["id"].get<std::string>() / "summary.json");
    EXPECT_EQ(p["channels"], sum["channel_order"]);
    for (const auto& name : p["channels"]) {
      for (const std::string w : {"max", "min"}) {
        const auto& mine = c["peaks"][name.get<std::string>()];
        const auto& theirs = sum["channels"][name.get<std::string>()];
        EXPECT_EQ(mine[w].get<double>(), theirs[w].get<double>());
        EXPECT_EQ(mine["at_" + w], theirs["at_" + w]["values"]) << c["id"] << " " << name;
        EXPECT_EQ(mine["x_" + w], theirs["at_" + w]["x"]) << c["id"] << " " << name;
      }
    }
  }
  // tools/sweep-plot.py: a PNG per channel and axis.
  const std::string plot = std::string("/usr/bin/python3 '") + TAXIDYN_SOURCE_DIR + "/tools/sweep-plot.py' '" +
                           (dir / "out").string() + "' >'" + (dir / "plot.log").string() + "' 2>&1";
  ASSERT_EQ(std::system(plot.c_str()), 0) << slurp(dir / "plot.log");
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(dir / "out" / "plots")) {
    pngs += slurp(e.path()).rfind("\x89PNG", 0) == 0 ? 1 : 0;
  }
  EXPECT_EQ(pngs, 2 * static_cast<int>(p["channels"].size()));
  // Run again: nothing to run, the same table.
  const std::string table = slurp(dir / "out" / "peaks.csv");
  const Result again = runTaxidyn(dir, "sweep '" + file.string() + "'");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_NE(again.err.find("9 done, 0 to run"), std::string::npos) << again.err;
  EXPECT_TRUE(slurp(dir / "out" / "peaks.csv") == table);
}

// Killed (SIGKILL, the sweep and so its cases) at 12 random points and run again until
// done: the table is byte-identical to an uninterrupted sweep's.
TEST(Sweep, KilledAnywhereAndResumedGivesTheSameTable) {
  const fs::path dir = scratchDir("sweep_");
  const fs::path ref = dir / "ref";
  fs::create_directories(ref);
  ASSERT_EQ(runTaxidyn(ref, "sweep -q '" + writeSweep(ref, sweepText()).string() + "'").status, 0);
  const std::string want[3] = {slurp(ref / "out" / "peaks.csv"), slurp(ref / "out" / "peaks.json"),
                               slurp(ref / "out" / "envelope.csv")};
  std::mt19937 rng(20261219);
  for (int trial = 0; trial < 12; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const fs::path t = dir / ("t" + std::to_string(trial));
    fs::create_directories(t);
    const fs::path file = writeSweep(t, sweepText());
    const int delay_ms = std::uniform_int_distribution<int>(0, 150)(rng);
    const pid_t pid = taxidyn::testing::startTaxidyn({"sweep", "-q", "--jobs", "2", file.string()}, t);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    ::kill(pid, SIGKILL);
    taxidyn::testing::waitExit(pid);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // its cases die with it
    const Result r = runTaxidyn(t, "sweep -q '" + file.string() + "'");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(slurp(t / "out" / "peaks.csv") == want[0]) << "peaks.csv differs after a kill at " << delay_ms << " ms";
    EXPECT_TRUE(slurp(t / "out" / "peaks.json") == want[1]) << "peaks.json differs";
    EXPECT_TRUE(slurp(t / "out" / "envelope.csv") == want[2]) << "envelope.csv differs";
  }
}

// A sweep killed after creating its directory and before renaming its manifest into it
// leaves an empty cases/ and sweep.json.tmp.<pid>: the next run takes that over (the
// race the kill test above met under ASan), and anything else there is still refused.
TEST(Sweep, AClaimKilledBeforeItsManifestLandedIsTakenOver) {
  const fs::path dir = scratchDir("sweep_");
  const fs::path file = writeSweep(dir, sweepText());
  fs::create_directories(dir / "out" / "cases");
  { std::ofstream(dir / "out" / "sweep.json.tmp.12345") << "{\n  \"sweep\": "; }
  const Result r = runTaxidyn(dir, "sweep -q '" + file.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "sweep.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / "sweep.json.tmp.12345"));

  const fs::path other = dir / "other";
  fs::create_directories(other / "out" / "cases");
  { std::ofstream(other / "out" / "notes.txt") << "mine\n"; }
  const Result refused = runTaxidyn(other, "sweep -q '" + writeSweep(other, sweepText()).string() + "'");
  EXPECT_EQ(refused.status, 2) << refused.err;
  EXPECT_NE(refused.err.find("holds no sweep.json"), std::string::npos) << refused.err;
  EXPECT_TRUE(fs::is_regular_file(other / "out" / "notes.txt"));
}

// A case that fails (RK4 beyond its stability limit: exit 3) is recorded with its status
// and message and does not stop the others; the sweep exits 5.
TEST(Sweep, AFailingCaseIsRecordedAndTheOthersRun) {
  const fs::path dir = scratchDir("sweep_");
  const std::string text = "base = \"" + reference() +
                           "\"\noutput = \"out\"\nset = { \"motion.duration\" = 5.0, \"analysis.integrator\" = \"rk4\", "
                           "\"analysis.th_modes\" = 26, \"analysis.fd_modes\" = 26, \"analysis.output_dt\" = 0.004 }\n"
                           "[[axis]]\nkey = \"analysis.dt\"\nvalues = [0.00025, 0.004, 0.0005]\n";
  const Result r = runTaxidyn(dir, "sweep -q '" + writeSweep(dir, text).string() + "'");
  EXPECT_EQ(r.status, 5) << r.err;
  const nlohmann::json p = readJson(dir / "out" / "peaks.json");
  EXPECT_EQ(p["done"], 2);
  EXPECT_EQ(p["cases"][0]["status"], "done");
  EXPECT_EQ(p["cases"][1]["status"], "failed");
  EXPECT_EQ(p["cases"][1]["exit"], 3);
  EXPECT_NE(p["cases"][1]["message"].get<std::string>().find("numerical fault at t = "), std::string::npos);
  EXPECT_EQ(p["cases"][2]["status"], "done");
}

// Refused with exit 2 before anything runs, the message naming what is wrong.
TEST(Sweep, BadSweepsAreRefusedBeforeAnythingRuns) {
  const fs::path dir = scratchDir("sweep_");
  const std::string base = "base = \"" + reference() + "\"\noutput = \"out\"\n";
  struct Bad {
    std::string text, words;
  };
  const std::vector<Bad> bad{
      {base + "[[axis]]\nkey = \"motion.sped\"\nvalues = [1.0]\n", "motion.sped: unknown key"},
      {base + "[[axis]]\nkey = \"motion.speed\"\nvalues = [600.0, -5.0]\n", "(in case case-0002: motion.speed = -5)"},
      {base + "[[axis]]\nkey = \"motion.speed\"\nvalues = []\n", "axis[0].values: got []; expected at least one value"},
      {base + "combine = \"zip\"\n[[axis]]\nkey = \"motion.speed\"\nvalues = [600.0, 700.0]\n"
              "[[axis]]\nkey = \"motion.duration\"\nvalues = [1.0]\n",
       "has 1 values and axis motion.speed, zipped with it, has 2"},
      {base + "[[axis]]\nname = \"w\"\nscale = [\"structure.wieght\"]\nvalues = [1.0]\n",
       "a numeric key of the base config"},
      {base + "[[axis]]\nkey = \"motion.speed\"\nvalues = [600.0]\n[[axis]]\nkey = \"motion.speed\"\nvalues = [700.0]\n",
       "expected axes with different names"},
  };
  for (size_t i = 0; i < bad.size(); ++i) {
    SCOPED_TRACE(bad[i].words);
    const fs::path file = writeSweep(dir, bad[i].text, "bad" + std::to_string(i) + ".toml");
    const Result r = runTaxidyn(dir, "sweep -q '" + file.string() + "'");
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find(bad[i].words), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(".toml"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out" / "cases")) << "something ran";
  }
  // A directory of another sweep's results.
  ASSERT_EQ(runTaxidyn(dir, "sweep -q '" + writeSweep(dir, sweepText(), "a.toml").string() + "'").status, 0);
  const std::string other = sweepText() + "\n[[axis]]\nkey = \"motion.start\"\nvalues = [0.0]\n";
  const Result r = runTaxidyn(dir, "sweep -q '" + writeSweep(dir, other, "b.toml").string() + "'");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("holds the results of another sweep"), std::string::npos) << r.err;
}

// --slurm without sbatch on PATH, and with an sbatch that refuses: exit 2 naming it.
// PATH is the test's own bin directory (and /bin for the fake sbatch's shell), so no
// real Slurm is ever reached.
TEST(Sweep, SlurmWithoutOrRefusingSbatchExitsTwo) {
  const fs::path dir = scratchDir("sweep_");
  const fs::path file = writeSweep(dir, sweepText());
  const fs::path bin = dir / "bin";
  fs::create_directories(bin);
  auto withPath = [&](const std::string& path) {
    const std::string cmd = "PATH='" + path + "' " + std::string(TAXIDYN_BINARY) + " sweep -q --slurm '" + file.string() +
                            "' >'" + (dir / "stdout").string() + "' 2>'" + (dir / "stderr").string() + "'";
    const int rc = std::system(cmd.c_str());
    return Result{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(dir / "stdout"), slurp(dir / "stderr")};
  };
  const Result none = withPath(bin.string());
  EXPECT_EQ(none.status, 2) << none.err;
  EXPECT_NE(none.err.find("sbatch not found on PATH"), std::string::npos) << none.err;
  std::ofstream(bin / "sbatch") << "#!/bin/sh\necho 'sbatch: error: Batch job submission failed: Invalid partition name specified' >&2\nexit 1\n";
  fs::permissions(bin / "sbatch", fs::perms::owner_all);
  const Result refused = withPath(bin.string() + ":/bin");
  EXPECT_EQ(refused.status, 2) << refused.err;
  EXPECT_NE(refused.err.find("Invalid partition name"), std::string::npos) << refused.err;
}

// The modes of a structure are solved once however many runs use it: two configs that
// differ in speed only share one eigensolution, and a weight change makes a second; the
// shared model equals the one built alone, exactly.
TEST(Sweep, ModeCacheSolvesEachStructureOnce) {
  using namespace taxidyn;
  run::ModeCache cache;
  const config::RunConfig a = config::loadConfig(reference(), {"motion.speed=600.0"});
  const config::RunConfig b = config::loadConfig(reference(), {"motion.speed=900.0"});
  const config::RunConfig c = config::loadConfig(reference(), {"structure.weight=60000.0"});
  const run::Model ma = run::buildModel(a, &cache), mb = run::buildModel(b, &cache), mc = run::buildModel(c, &cache);
  EXPECT_EQ(cache.solved(), 2);
  EXPECT_EQ(cache.hits(), 1);
  const run::Model alone = run::buildModel(b);
  EXPECT_TRUE(mb.modes.omega == alone.modes.omega);
  EXPECT_TRUE(mb.modes.map_q == alone.modes.map_q);
  EXPECT_TRUE(mb.modes.gear_rows == alone.modes.gear_rows);
  EXPECT_FALSE(mc.modes.omega == ma.modes.omega);
}

// An imported structure (a model saved in the neutral modal format) is read once per
// file and request: two speeds share it, a changed request (another recovery) reads it
// again; the shared model's runs equal the ones that read it themselves, exactly.
TEST(Sweep, ModeCacheReadsEachImportedModelOnce) {
  using namespace taxidyn;
  const fs::path dir = scratchDir("sweep_");
  const Result saved = runTaxidyn(dir, "modes -q '" + reference() + "' --save '" + (dir / "model.toml").string() + "'");
  ASSERT_EQ(saved.status, 0) << saved.err;
  const fs::path twin = dir / "twin.toml";
  taxidyn::testing::writeText(twin, taxidyn::testing::withoutStructure(slurp(reference())) +
                                        "\n[structure]\ntype = \"modal\"\nfile = \"model.toml\"\n");
  run::ModeCache cache;
  const config::RunConfig a = config::loadConfig(twin.string(), {"motion.speed=600.0"});
  const config::RunConfig b = config::loadConfig(twin.string(), {"motion.speed=900.0"});
  const config::RunConfig c = config::loadConfig(twin.string(), {"output.recovery=[\"fs\"]"});
  EXPECT_EQ(run::modelKey(a), run::modelKey(b));
  EXPECT_NE(run::modelKey(a), run::modelKey(c));
  const run::Model ma = run::buildModel(a, &cache), mb = run::buildModel(b, &cache), mc = run::buildModel(c, &cache);
  EXPECT_EQ(cache.solved(), 2);
  EXPECT_EQ(cache.hits(), 1);
  const run::Model alone = run::buildModel(b);
  EXPECT_TRUE(mb.modes.omega == alone.modes.omega);
  EXPECT_TRUE(mb.modes.map_q == alone.modes.map_q);
  EXPECT_TRUE(mb.modes.gear_rows == alone.modes.gear_rows);
  EXPECT_TRUE(mc.modes.map_q == run::buildModel(c).modes.map_q);
}

// A scale axis on an entry of an array of named tables (the fighter's fuel cell, by
// its name, as --set addresses it): each case sets base × factor, exactly as printed.
TEST(Sweep, ScaleReachesNamedArrayEntries) {
  using namespace taxidyn;
  const fs::path dir = scratchDir("sweep_");
  const fs::path file = writeSweep(dir, "base = \"" + taxidyn::testing::sourceFile("configs/fighter-class.toml") +
                                            "\"\noutput = \"out\"\n[[axis]]\nname = \"fuel\"\n"
                                            "scale = [\"structure.masses.fuel_cell_1.weight\"]\nvalues = [0.5, 1.5]\n");
  const config::SweepSpec s = config::loadSweep(file.string());
  const std::vector<config::SweepCase> cases = config::expandCases(s);
  ASSERT_EQ(cases.size(), 2u);
  const config::RunConfig base = config::loadConfig(taxidyn::testing::sourceFile("configs/fighter-class.toml"));
  double w = 0;
  for (const auto& m : base.stick.masses) {
    if (m.name == "fuel_cell_1") w = m.mass * base.stick.gravity;
  }
  ASSERT_GT(w, 0.0);
  EXPECT_NEAR(w, 750.0, 1e-12 * 750.0);  // the config's weight = 750.0
  EXPECT_EQ(cases[0].sets[0], "structure.masses.fuel_cell_1.weight=375.0");
  EXPECT_EQ(cases[1].sets[0], "structure.masses.fuel_cell_1.weight=1125.0");
  const config::RunConfig c = config::loadConfig(taxidyn::testing::sourceFile("configs/fighter-class.toml"), cases[1].sets);
  for (const auto& m : c.stick.masses) {
    if (m.name == "fuel_cell_1") {
      EXPECT_NEAR(m.mass * c.stick.gravity, 1125.0, 1e-12 * 1125.0);
    }
  }
}
