// The FE importer on a Nastran punch file written by hand: 3 grids on a line with
// lumped masses and pitch inertias, the solver's 2 rigid modes as an arbitrary mix,
// and 2 flexible modes whose shapes, frequencies and signs are known in closed form.
// The importer must replace the rigid modes by the constructed ones, flip the flexible
// modes to the sign rule, map R2 to the slope a = −R2, and build the run's rows and
// maps from them; a config of type nastran must run on them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "support/cli_helpers.hpp"
#include "support/config_text.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/import/fe_importer.hpp"
#include "taxidyn/import/nastran.hpp"

namespace {

namespace fs = std::filesystem;
using namespace taxidyn;

// Grids at x = 0, 100, 200 (y = 0) with masses 1, 2, 1 and pitch inertias 100 each:
// M = diag(1, 2, 1) on w, 100 on each a. Rigid: bounce and pitch about x = 100.
// Flexible A: w = (1, −1, 1)/2, a = 0 (unit modal mass: (1 + 2 + 1)/4); B: w = 0,
// a = (1, −2, 1)/√600 (100·6/600). Both are M-orthogonal to the rigid modes and
// to each other. The file gives A and B with the wrong sign (the sign rule: w at the
// first grid positive; for B, without w, a at the first grid positive).
constexpr double kFa = 5.0, kFb = 12.0;  // [Hz]
const double kB = 1 / std::sqrt(600.0);

struct Mode {
  double lambda;
  double w[3], a[3];
};

std::string field18(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%18.6E", v);
  return buf;
}

void writePunch(const fs::path& p, const std::vector<Mode>& modes) {
  std::string out;
  int seq = 0;
  auto rec = [&](std::string line) {
    line.resize(72, ' ');
    char buf[16];
    std::snprintf(buf, sizeof buf, "%8d", ++seq);
    out += line + buf + "\n";
  };
  for (size_t m = 0; m < modes.size(); ++m) {
    rec("$TITLE   = HAND-WRITTEN MODES");
    rec("$EIGENVECTOR");
    rec("$REAL OUTPUT");
    rec("$SUBCASE ID =           1");
    char hdr[80];
    std::snprintf(hdr, sizeof hdr, "$EIGENVALUE = %14.6E  MODE = %5zu", modes[m].lambda, m + 1);
    rec(hdr);
    for (int k = 0; k < 3; ++k) {
      char id[16];
      std::snprintf(id, sizeof id, "%10d", 101 + k);
      // T1 T2 T3, then R1 R2 R3 with R2 = −a (x aft, y right, z up).
      rec(std::string(id) + "       G" + field18(0) + field18(0) + field18(modes[m].w[k]));
      rec("-CONT-            " + field18(0) + field18(-modes[m].a[k]) + field18(0));
    }
  }
  taxidyn::testing::writeText(p, out);
}

void writeBulk(const fs::path& p) {
  std::string out = "BEGIN BULK\n";
  for (int k = 0; k < 3; ++k) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "GRID    %8d        %8.1f%8.1f%8.1f\n", 101 + k, 100.0 * k, 0.0, 0.0);
    out += buf;
    std::snprintf(buf, sizeof buf, "CONM2   %8d%8d        %8.1f%8.1f%8.1f%8.1f        +M%d\n", k + 1, 101 + k,
                  k == 1 ? 2.0 : 1.0, 0.0, 0.0, 0.0, k);
    out += buf;
    std::snprintf(buf, sizeof buf, "+M%d     %8.1f%8.1f%8.1f\n", k, 0.0, 0.0, 100.0);
    out += buf;
  }
  taxidyn::testing::writeText(p, out + "ENDDATA\n");
}

std::vector<Mode> handModes() {
  const double wa = 2 * M_PI * kFa, wb = 2 * M_PI * kFb;
  return {
      {1.2e-7, {0.3, 0.3 + 0.001 * 100, 0.3 + 0.001 * 200}, {0.001, 0.001, 0.001}},  // bounce + pitch
      {-2.5e-8, {0.2, 0.2 - 0.003 * 100, 0.2 - 0.003 * 200}, {-0.003, -0.003, -0.003}},
      {wa * wa, {-0.5, 0.5, -0.5}, {0, 0, 0}},         // A, flipped
      {wb * wb, {0, 0, 0}, {-kB, 2 * kB, -kB}},        // B, flipped
  };
}

TEST(FeImporter, HandWrittenPunchImportsToKnownNumbers) {
  const fs::path dir = taxidyn::testing::scratchDir("feimp_");
  writePunch(dir / "m.pch", handModes());
  writeBulk(dir / "m.bdf");
  structure::ModelRequest req;
  req.gear_nodes = {0, 2};
  structure::PointParams pt;
  pt.name = "p";
  pt.node = 1;
  pt.dx = 10;
  pt.quantities = {structure::PointQuantity::Displacement};
  req.points = {pt};
  structure::CutParams cut;
  cut.name = "M";
  cut.node = 1;
  cut.load = structure::CutLoad::Moment;
  cut.grids = {2};  // beyond x = 100
  req.cuts = {cut};
  req.recovery = {structure::Recovery::ForceSummation};
  import::FeImportParams p;
  p.file = (dir / "m.pch").string();
  p.gravity = 386.088;
  p.damping = 0.03;
  import::ImportReport rep;
  const import::NastranFiles files{(dir / "m.pch").string(), (dir / "m.bdf").string()};
  const structure::ModalModel m = import::importFe(
      [&](structure::fe::ImportSink& s) { import::readNastran(files, s); }, p, {"101", "102", "103"}, req, &rep);

  ASSERT_EQ(m.modes(), 4);
  EXPECT_EQ(rep.rigid_dropped, 2);
  EXPECT_EQ(rep.flexible_kept, 2);
  EXPECT_TRUE(rep.rotations);
  // Constructed rigid modes: total mass, pitch inertia about the cg (x = 100) with the
  // three grids' inertias.
  EXPECT_EQ(m.kind[0], structure::ModeKind::Bounce);
  EXPECT_EQ(m.kind[1], structure::ModeKind::Pitch);
  EXPECT_DOUBLE_EQ(m.gen_mass(0), 4.0);
  EXPECT_DOUBLE_EQ(m.gen_mass(1), 1e4 + 1e4 + 300);
  EXPECT_NEAR(m.omega(2), 2 * M_PI * kFa, 1e-6 * m.omega(2));  // λ to 7 digits in the file
  EXPECT_NEAR(m.omega(3), 2 * M_PI * kFb, 1e-6 * m.omega(3));
  EXPECT_EQ(m.zeta(2), 0.03);
  EXPECT_EQ(m.zeta(0), 0.0);
  // Gear rows at 101 and 103: bounce 1, pitch ∓100, A +0.5 after the sign rule, B 0.
  const double rows[2][4] = {{1, -100, 0.5, 0}, {1, 100, 0.5, 0}};
  for (int g = 0; g < 2; ++g) {
    for (int j = 0; j < 4; ++j) EXPECT_NEAR(m.gear_rows(g, j), rows[g][j], 1e-12) << g << "," << j;
  }
  // The point at 102 with a 10 in arm: w + 10·a; B's a there is −2/√600 after its flip.
  const int pc = 1;  // channels: M.fs, then p.w
  EXPECT_EQ(m.channel_names[pc], "p.w");
  EXPECT_NEAR(m.map_q(pc, 2), -0.5, 1e-12);
  EXPECT_NEAR(m.map_q(pc, 3), 10 * (-2 * kB), 1e-6);
  EXPECT_NEAR(m.map_q(pc, 1), 0 + 10 * 1.0, 1e-12);
  // The cut at 102 beyond (grid 103): r = (100, 1, 0), M·r = (100, 100, 0); the moment
  // is minus the generalized force on the +e side.
  EXPECT_NEAR(m.map_a(0, 0), -100, 1e-9);
  EXPECT_NEAR(m.map_a(0, 1), -(100 * 100 + 100), 1e-9);
  EXPECT_NEAR(m.map_a(0, 2), -100 * 0.5, 1e-9);
  EXPECT_NEAR(m.map_a(0, 3), -100 * kB, 1e-6);
  EXPECT_NEAR(m.map_c(0), -100 * 386.088, 1e-9);
  EXPECT_NEAR(m.map_f(0, 1), 100, 1e-12);
  EXPECT_EQ(m.map_f(0, 0), 0);
  EXPECT_NEAR(m.map_v(0, 2), m.map_a(0, 2) * 2 * 0.03 * m.omega(2), 1e-9);
  // The checks of the report: exact orthogonality up to the file's 7 digits.
  EXPECT_LT(rep.rigid_coupling, 1e-6);
  EXPECT_LT(rep.offdiag_max, 1e-6);
  EXPECT_NEAR(rep.gen_mass_min, 1, 1e-6);
  EXPECT_NEAR(rep.gen_mass_max, 1, 1e-6);
}

TEST(FeImporter, RefusesWhatTheRunCannotUse) {
  const fs::path dir = taxidyn::testing::scratchDir("feimp_");
  writeBulk(dir / "m.bdf");
  const import::NastranFiles files{(dir / "m.pch").string(), (dir / "m.bdf").string()};
  auto import = [&](std::vector<Mode> modes, double rigid_below = 0.05) {
    writePunch(dir / "m.pch", modes);
    import::FeImportParams p;
    p.file = files.punch;
    p.gravity = 386.088;
    p.rigid_below = rigid_below;
    structure::ModelRequest req;
    req.gear_nodes = {0};
    return import::importFe([&](structure::fe::ImportSink& s) { import::readNastran(files, s); }, p, {}, req);
  };
  auto refused = [&](std::vector<Mode> modes, const std::string& phrase, double rigid_below = 0.05) {
    try {
      import(std::move(modes), rigid_below);
      ADD_FAILURE() << "accepted; expected: " << phrase;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("m.pch"), std::string::npos) << e.what();
    }
  };
  std::vector<Mode> modes = handModes();
  // One rigid mode too few: a constrained FE model.
  refused({modes[1], modes[2], modes[3]}, "has 1 modes below rigid_below = 0.05 Hz; expected the 2 rigid-body modes");
  // A negative eigenvalue beyond the rigid ones.
  std::vector<Mode> neg = modes;
  neg[3].lambda = -1.0;
  refused(neg, "mode 4 has the negative frequency");
  // Frequencies out of order.
  std::vector<Mode> order = modes;
  std::swap(order[2], order[3]);
  refused(order, "follows one at 12 Hz; expected ascending frequencies");
  // The rigid modes are found by rigid_below: below it the solver's round-off (here a
  // negative eigenvalue) reads as a flexible mode, and is refused as one.
  refused(modes, "mode 2 has the negative frequency", 1e-6);
}

// The hand-written model run by a config of type nastran, its gears on grids 101, 103:
// the statics are the determinate ones of a weight of 4·g on supports at 0 and 200.
TEST(FeImporter, ANastranConfigRuns) {
  const fs::path dir = taxidyn::testing::scratchDir("feimp_");
  writePunch(dir / "m.pch", handModes());
  writeBulk(dir / "m.bdf");
  std::string cfg = taxidyn::testing::withoutStructure(taxidyn::testing::slurp(taxidyn::testing::referenceConfigFile()));
  cfg = taxidyn::testing::replaced(cfg, "x = 100.0 ", "grid = 101 ");
  cfg = taxidyn::testing::replaced(cfg, "x = 800.0 ", "grid = 103 ");
  cfg = taxidyn::testing::replaced(cfg, "recovery = [\"md\", \"fs\"]", "recovery = [\"fs\"]");
  cfg += "\n[structure]\ntype = \"nastran\"\npunch = \"m.pch\"\nbulk = \"m.bdf\"\n";
  taxidyn::testing::writeText(dir / "n.toml", cfg);
  const auto r = taxidyn::testing::runTaxidyn(dir, "static -q --set analysis.th_modes=4 --set analysis.fd_modes=4 '" +
                                                       (dir / "n.toml").string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("nose.load,772.176"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("main.load,772.176"), std::string::npos) << r.out;
  const auto run = taxidyn::testing::runTaxidyn(dir, "run -q --set analysis.th_modes=4 --set analysis.fd_modes=4 "
                                                     "--set motion.duration=0.5 -o '" + (dir / "o.csv").string() + "' '" +
                                                     (dir / "n.toml").string() + "'");
  EXPECT_EQ(run.status, 0) << run.err;
  EXPECT_EQ(taxidyn::testing::lines(taxidyn::testing::slurp(dir / "o.csv")), 252);
  // The imported model saved (binary) and run from: byte for byte the same.
  const std::string sets = "--set analysis.th_modes=4 --set analysis.fd_modes=4 --set motion.duration=0.5 ";
  const auto save = taxidyn::testing::runTaxidyn(dir, "modes -q '" + (dir / "n.toml").string() + "' " + sets +
                                                      "--save '" + (dir / "saved.f64").string() + "'");
  ASSERT_EQ(save.status, 0) << save.err;
  taxidyn::testing::writeText(dir / "s.toml", taxidyn::testing::withoutStructure(cfg) +
                                                  "\n[structure]\ntype = \"modal\"\nfile = \"saved.f64\"\n");
  const auto again = taxidyn::testing::runTaxidyn(dir, "run -q " + sets + "-o '" + (dir / "s.csv").string() + "' '" +
                                                       (dir / "s.toml").string() + "'");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_TRUE(taxidyn::testing::slurp(dir / "o.csv") == taxidyn::testing::slurp(dir / "s.csv"));
}

}  // namespace
