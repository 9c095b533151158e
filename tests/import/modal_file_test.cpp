// The neutral modal format: `taxidyn modes --save` then `[structure] type = "modal"`
// reproduces the original run byte for byte; cuts made later on a saved model's grids
// keep the statics the lumped masses must keep; bad files are refused with file and line.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <limits>
#include <tuple>
#include <fstream>
#include <sstream>
#include <string>

#include "support/cli_helpers.hpp"
#include "support/config_text.hpp"

namespace {

namespace fs = std::filesystem;
using taxidyn::testing::runTaxidyn;
using taxidyn::testing::scratchDir;
using taxidyn::testing::slurp;
using taxidyn::testing::withoutStructure;
const auto write = taxidyn::testing::writeText;

using taxidyn::testing::sourceFile;

// Saves the model of `config` in `dir` and writes a config running from it with `extra`
// TOML appended; returns that config's path.
fs::path modalTwin(const fs::path& dir, const std::string& config, const std::string& extra = "",
                   const std::string& sets = "", const std::string& model = "model.toml") {
  const auto r = runTaxidyn(dir, "modes -q '" + config + "' " + sets + " --save '" + (dir / model).string() + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  const fs::path twin = dir / "twin.toml";
  write(twin, withoutStructure(slurp(config)) + "\n[structure]\ntype = \"modal\"\nfile = \"" + model + "\"\n" + extra);
  return twin;
}

// The configs, each saved as text (model.toml) and as the binary twin (model.f64).
class SaveRoundTrip : public ::testing::TestWithParam<std::tuple<const char*, const char*>> {};

TEST_P(SaveRoundTrip, RunFromTheSavedModelIsByteIdentical) {
  const fs::path dir = scratchDir("modal_");
  const std::string config = sourceFile(std::string("configs/") + std::get<0>(GetParam()));
  const std::string sets = "--set motion.duration=0.6";
  const fs::path twin = modalTwin(dir, config, "", sets, std::get<1>(GetParam()));
  const auto a = runTaxidyn(dir, "run -q '" + config + "' " + sets + " -o '" + (dir / "a.csv").string() + "'");
  const auto b = runTaxidyn(dir, "run -q '" + twin.string() + "' " + sets + " -o '" + (dir / "b.csv").string() + "'");
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  const std::string x = slurp(dir / "a.csv"), y = slurp(dir / "b.csv");
  EXPECT_GT(taxidyn::testing::lines(x), 300);
  EXPECT_TRUE(x == y) << "the run from the saved model differs from the original";
  // The statics too, in the run's modes and in all of them.
  const auto sa = runTaxidyn(dir, "static -q '" + config + "'");
  const auto sb = runTaxidyn(dir, "static -q '" + twin.string() + "'");
  ASSERT_EQ(sb.status, 0) << sb.err;
  EXPECT_EQ(sa.out, sb.out);
}

INSTANTIATE_TEST_SUITE_P(Configs, SaveRoundTrip,
                         ::testing::Combine(::testing::Values("reference-beam-am2.toml", "stick-demo.toml",
                                                              "three-gear-beam.toml"),
                                            ::testing::Values("model.toml", "model.f64")));
// A fine model's binary twin (17 MB: its reader's buffer refilled some 70 times).
INSTANTIATE_TEST_SUITE_P(Fine, SaveRoundTrip,
                         ::testing::Combine(::testing::Values("beam600-20ch.toml"), ::testing::Values("model.f64")));

// The binary twin's data is checked against its sidecar: size, finite values.
TEST(SavedModelBadInput, BinaryDataIsCheckedAgainstItsSidecar) {
  const fs::path dir = scratchDir("modal_");
  const fs::path twin = modalTwin(dir, sourceFile("configs/reference-beam-am2.toml"), "", "", "model.f64");
  const std::string data = slurp(dir / "model.f64");
  write(dir / "model.f64", data.substr(0, data.size() - 8));
  auto r = runTaxidyn(dir, "check '" + twin.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("model.f64: has " + std::to_string(data.size() - 8) + " bytes; expected " +
                       std::to_string(data.size())), std::string::npos) << r.err;
  std::string nan = data;
  const double q = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(nan.data() + 8 * (4 * 3), &q, 8);  // mode 4's omega
  write(dir / "model.f64", nan);
  r = runTaxidyn(dir, "check '" + twin.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("block modes row 3 column 0 is not finite"), std::string::npos) << r.err;
  write(dir / "model.f64", data);
  write(dir / "model.f64.json", slurp(dir / "model.f64.json").substr(0, 100));
  r = runTaxidyn(dir, "check '" + twin.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("model.f64.json: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("expected JSON"), std::string::npos) << r.err;
}

// Static value of a channel in `taxidyn static` output (the run's column).
double staticValue(const std::string& out, const std::string& name) {
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(name + ",", 0) == 0) {
      const auto c = line.find(',', name.size() + 1);
      return std::stod(line.substr(name.size() + 1, c - name.size() - 1));
    }
  }
  ADD_FAILURE() << "no channel " << name;
  return 0;
}

// A wing-root cut made on the saved model's grids (free body: the grids beyond WR1,
// masses lumped half to each element end) against the stick model's own cut (element
// WR2E and beyond, consistent masses). Lumping keeps each element's static moment
// about its end (wL·L/2 either way), so the static moment agrees to round-off; the
// shear misses the half of WR2E's weight lumped at WR1 (on the cut): exactly wL/2.
TEST(SavedModelCuts, GridCutKeepsTheStaticMomentAndMissesHalfTheCutElementsWeight) {
  const fs::path dir = scratchDir("modal_");
  const std::string config = sourceFile("configs/stick-demo.toml");
  const fs::path twin = modalTwin(dir, config,
                                  "\n[cut.root_V]\ngrid = \"WR1\"\naxis = \"y\"\nfree_body = \"beyond\"\nload = \"shear\"\n"
                                  "\n[cut.root_M]\ngrid = \"WR1\"\naxis = \"y\"\nfree_body = \"beyond\"\nload = \"moment\"\n");
  // md needs the cut's section forces, which a saved model does not have: refused, naming the cut.
  const auto md = runTaxidyn(dir, "check '" + twin.string() + "'");
  EXPECT_EQ(md.status, 2);
  EXPECT_NE(md.err.find("cut.root_M: mode-displacement (md) recovery needs the modal loads"), std::string::npos) << md.err;
  std::string fs_only = slurp(twin);
  fs_only.replace(fs_only.find("recovery = [\"md\", \"fs\"]"), 23, "recovery = [\"fs\"]");
  write(twin, fs_only);
  const auto s = runTaxidyn(dir, "static -q '" + config + "'");
  const auto t = runTaxidyn(dir, "static -q '" + twin.string() + "'");
  ASSERT_EQ(t.status, 0) << t.err;
  const double m_stick = staticValue(s.out, "wing_root_M.fs"), m_grid = staticValue(t.out, "root_M.fs");
  EXPECT_NEAR(m_grid, m_stick, 1e-9 * std::abs(m_stick));
  const double half_weight = 0.5 * 8.0 * 60.0;  // wing_inner: 8 lbf/in over WR2E's 60 in
  // V is the other part's (upward) force on the free body: its weight, less that half.
  EXPECT_NEAR(staticValue(t.out, "root_V.fs") - staticValue(s.out, "wing_root_V.fs"), -half_weight, 1e-9 * half_weight);
}

TEST(SavedModelCuts, GearsAtOtherGridsThanSavedAreRefused) {
  const fs::path dir = scratchDir("modal_");
  const std::string config = sourceFile("configs/three-gear-beam.toml");
  const fs::path twin = modalTwin(dir, config);
  std::string text = slurp(twin);
  // Move the aft main gear to another node.
  const auto at = text.find("[gear.main_aft]");
  ASSERT_NE(at, std::string::npos);
  const auto node = text.find("x = 900.0", at);
  ASSERT_NE(node, std::string::npos);
  text.replace(node, 9, "x = 800.0");
  write(dir / "moved.toml", text);
  const auto r = runTaxidyn(dir, "check '" + (dir / "moved.toml").string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("was saved for gears at grids"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("model.toml: gears"), std::string::npos) << r.err;
}

// Lift on a saved model: at a saved gear's grid the saved channels' gear terms carry it,
// and the statics equal the original model's with the same lift (the gear loads and fs
// to 1e-9); at another grid the saved channels have no term for it: refused, saying why.
TEST(SavedModelLift, LiftAtASavedGearsGridRunsAndElsewhereIsRefused) {
  const fs::path dir = scratchDir("modal_");
  const std::string config = sourceFile("configs/reference-beam-am2.toml");
  const std::string lift = "\n[lift]\ndensity = 1.1463e-7\narea = 20000.0\ncl = 0.5\n[[lift.share]]\n";
  const fs::path twin = modalTwin(dir, config, lift + "grid = 9\nfraction = 1.0\n");
  write(dir / "original.toml", slurp(config) + lift + "node = 9\nfraction = 1.0\n");
  const auto s = runTaxidyn(dir, "static -q '" + (dir / "original.toml").string() + "'");
  const auto t = runTaxidyn(dir, "static -q '" + twin.string() + "'");
  ASSERT_EQ(s.status, 0) << s.err;
  ASSERT_EQ(t.status, 0) << t.err;
  for (const char* ch : {"nose.load", "main.load", "V9_fore.fs", "M4_aft.fs"}) {
    const double a = staticValue(s.out, ch), b = staticValue(t.out, ch);
    EXPECT_NEAR(b, a, 1e-9 * std::abs(a)) << ch;
  }
  std::string text = slurp(twin);
  text.replace(text.find("grid = 9\nfraction"), 8, "grid = 6");
  write(dir / "elsewhere.toml", text);
  const auto r = runTaxidyn(dir, "check '" + (dir / "elsewhere.toml").string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("model.toml: lift: channel"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("without the lift's input at grid 6"), std::string::npos) << r.err;
}

// Bad tables: exit 2, the table's file, its line and what was expected.
TEST(SavedModelBadInput, TablesAreCheckedLineByLine) {
  const fs::path dir = scratchDir("modal_");
  const fs::path twin = modalTwin(dir, sourceFile("configs/reference-beam-am2.toml"));
  const std::string modes = slurp(dir / "model.modes.csv"), shapes = slurp(dir / "model.shapes.csv");
  struct Case {
    std::string file, text, expect;
  };
  std::string nan_modes = modes;
  const auto third = nan_modes.find("\n3,flexible,") + 12;
  nan_modes.replace(third, nan_modes.find(',', third) - third, "nan");
  std::string short_shapes = shapes.substr(0, shapes.find('\n', shapes.find('\n') + 1)) + "\n2,w,1\n";
  const Case cases[] = {
      {"model.modes.csv", nan_modes, "model.modes.csv: line 4: got \"nan"},
      {"model.modes.csv", "mode,kind\n", "expected the header mode,kind,omega"},
      {"model.shapes.csv", short_shapes, "model.shapes.csv: line 3: got 3 fields"},
      {"model.modes.csv", "", "got an empty table; expected a header row"},
  };
  for (const Case& c : cases) {
    const std::string keep = slurp(dir / c.file);
    write(dir / c.file, c.text);
    const auto r = runTaxidyn(dir, "check '" + twin.string() + "'");
    EXPECT_EQ(r.status, 2) << c.expect;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
    write(dir / c.file, keep);
  }
  // A header that is not a modal model's, and one that is a directory.
  write(dir / "model.toml", "format = \"other\"\n");
  auto r = runTaxidyn(dir, "check '" + twin.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("model.toml: format: expected \"taxidyn-modal\""), std::string::npos) << r.err;
  fs::remove(dir / "model.toml");
  fs::create_directory(dir / "model.toml");
  r = runTaxidyn(dir, "check '" + twin.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("it is a directory"), std::string::npos) << r.err;
}

}  // namespace
