// Real round trips through CalculiX (tools/setup.sh installs ccx): the decks written
// here, ccx run in the test's scratch directory, its modes imported as a run's
// structure (the importer replaces the rigid modes, applies the sign rule, lumps the
// masses) and compared with the continuum beam and with taxidyn's own builders.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "support/ccx_decks.hpp"
#include "support/cli_helpers.hpp"
#include "support/config_text.hpp"
#include "support/run_helpers.hpp"
#include "taxidyn/config/config.hpp"
#include "taxidyn/run/simulation.hpp"

namespace {

namespace fs = std::filesystem;
using namespace taxidyn;
using taxidyn::testing::replaced;
using taxidyn::testing::slurp;
using taxidyn::testing::withoutStructure;
using taxidyn::testing::writeText;

// β_n·L of the free-free beam's flexible modes.
double betaL(int n) {
  static const double first[] = {4.730040744862704, 7.853204624095838, 10.99560783800167, 14.13716549125746,
                                 17.27875965739948};
  return n <= 5 ? first[n - 1] : (2 * n + 1) * M_PI / 2;
}

// The continuum mode n at x, unit generalized mass (∫ m̄ φ² = 1), φ(0) > 0.
double continuumShape(int n, double x, double L, double mbar) {
  const double b = betaL(n), bx = b * x / L;
  // φ = cosh + cos − σ(sinh + sin), with cosh − σ·sinh = e^{−βx} + (1 − σ)·sinh: no
  // cancellation of the growing terms at high n (1 − σ in closed form).
  const double sigma = (std::cosh(b) - std::cos(b)) / (std::sinh(b) - std::sin(b));
  const double one_minus_sigma = (std::cos(b) - std::sin(b) - std::exp(-b)) / (std::sinh(b) - std::sin(b));
  const double phi = std::exp(-bx) + one_minus_sigma * std::sinh(bx) + std::cos(bx) - sigma * std::sin(bx);
  return phi / std::sqrt(mbar * L);  // ∫0^L φ² dx = L for this normalization
}

// The reference config with its structure replaced by `structure` (TOML) and two of
// its cuts made on grids (the free body the grids aft of x = 300, fore of x = 800): md
// from ccx's modal section forces there, fs from the grids' lumped masses.
std::string importedReference(const std::string& structure, bool md) {
  std::string text = withoutStructure(slurp(taxidyn::testing::referenceConfigPath()));
  if (!md) text = replaced(text, "recovery = [\"md\", \"fs\"]", "recovery = [\"fs\"]");
  text += "\n[structure]\n" + structure +
          "\n[cut.M4_aft]\nx = 300.0\naxis = \"x\"\nfree_body = \"beyond\"\nload = \"moment\"\n"
          "\n[cut.V5_aft]\nx = 400.0\naxis = \"x\"\nfree_body = \"beyond\"\nload = \"shear\"\n";
  // md shear at the gear grid is refused (the nodal section force averages the jump).
  if (!md) text += "\n[cut.V9_fore]\nx = 800.0\naxis = \"x\"\nfree_body = \"behind\"\nload = \"shear\"\n";
  return text;
}

class CalculixBeam240 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // The suite's own directory in this process (ctest runs each test in a process of
    // its own, two at a time: ccx runs once per process), emptied first.
    dir_ = new fs::path(fs::path(::testing::TempDir()) / ("ccxrt_CalculixBeam240_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    taxidyn::testing::writeBeamDeck(*dir_ / "beam.inp", 240, 24);
    ok_ = taxidyn::testing::runCcx(*dir_, "beam");
    const std::string structure = "type = \"calculix\"\nfrd = \"beam.frd\"\ndat = \"beam.dat\"\ninp = \"beam.inp\"\ndamping = 0.02\n";
    writeText(*dir_ / "ccx.toml", importedReference(structure, false));
    writeText(*dir_ / "ccx_md.toml", importedReference(structure, true));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  void SetUp() override { ASSERT_TRUE(ok_) << "ccx failed"; }
  static fs::path* dir_;
  static bool ok_;
};
fs::path* CalculixBeam240::dir_ = nullptr;
bool CalculixBeam240::ok_ = false;

constexpr double kL = 1200.0, kEI = 2.9e9, kMbar = 55296.0 / 386.088 / 1200.0;

TEST_F(CalculixBeam240, FrequenciesAndGearShapesMatchTheContinuumBeam) {
  const run::Model m = run::buildModel(config::loadConfig((*dir_ / "ccx.toml").string()));
  const structure::ModalModel& mm = m.modes;
  ASSERT_EQ(mm.rigid.size(), 2u);
  ASSERT_GE(mm.modes(), 18);
  double max8 = 0, max16 = 0, shape = 0;
  for (int n = 1; n <= 16; ++n) {
    const int j = 1 + n;
    const double exact = betaL(n) * betaL(n) * std::sqrt(kEI / (kMbar * std::pow(kL, 4)));
    const double err = std::abs(mm.omega(j) / exact - 1);
    (n <= 8 ? max8 : max16) = std::max(n <= 8 ? max8 : max16, err);
    const double peak = 2.0 / std::sqrt(kMbar * kL);  // |φ| at the free ends
    const double xs[] = {100.0, 800.0};
    for (int g = 0; g < 2; ++g)
      shape = std::max(shape, std::abs(mm.gear_rows(g, j) - continuumShape(n, xs[g], kL, kMbar)) / peak);
  }
  EXPECT_LT(max8, 2e-4) << "flexible modes 1-8 against the continuum";
  EXPECT_LT(std::max(max8, max16), 5e-4) << "flexible modes 1-16 against the continuum";
  EXPECT_LT(shape, 1e-4) << "gear-node shapes against the continuum (16 modes, sign rule applied)";
  // The constructed rigid modes: the beam's mass and pitch inertia about its centre.
  EXPECT_NEAR(mm.gen_mass(0), kMbar * kL, 1e-12 * kMbar * kL);
  EXPECT_NEAR(mm.gen_mass(1), kMbar * std::pow(kL, 3) / 12, 1e-4 * kMbar * std::pow(kL, 3) / 12);
  std::printf("ccx 240 x B32R: frequency error modes 1-8 %.2e, 9-16 %.2e; gear shapes %.2e of max\n", max8, max16, shape);
}

TEST_F(CalculixBeam240, StaticStrutForcesAreTheDeterminateOnes) {
  const run::Model m = run::buildModel(config::loadConfig((*dir_ / "ccx.toml").string()));
  EXPECT_NEAR(m.statics.gears[0].load, 15798.857142857143, 1e-5 * 15798.857142857143);
  EXPECT_NEAR(m.statics.gears[1].load, 39497.142857142857, 1e-5 * 39497.142857142857);
}

// Max |a − b| over a channel, relative to its range in b; `dynamic`: of the changes
// from the first row (the static values taken out).
double relativeDifference(const taxidyn::testing::MemorySink& a, const taxidyn::testing::MemorySink& b,
                          const std::string& name, bool dynamic = false) {
  const int ca = a.column(name), cb = b.column(name);
  EXPECT_GT(ca, 0) << name;
  EXPECT_GT(cb, 0) << name;
  EXPECT_EQ(a.rows.size(), b.rows.size());
  double lo = INFINITY, hi = -INFINITY, d = 0;
  for (size_t i = 0; i < std::min(a.rows.size(), b.rows.size()); ++i) {
    lo = std::min(lo, b.rows[i][cb]);
    hi = std::max(hi, b.rows[i][cb]);
    const double off = dynamic ? a.rows[0][ca] - b.rows[0][cb] : 0.0;
    d = std::max(d, std::abs(a.rows[i][ca] - b.rows[i][cb] - off));
  }
  return d / (hi - lo);
}

TEST_F(CalculixBeam240, RunAgreesWithTaxidynsOwn240ElementBeam) {
  const auto ccx = taxidyn::testing::runToMemory(config::loadConfig((*dir_ / "ccx.toml").string()));
  const auto own = taxidyn::testing::runToMemory(
      taxidyn::testing::referenceConfig({"structure.elements=240"}));
  double strut = 0;
  for (const char* ch : {"nose.strut_force", "main.strut_force"}) strut = std::max(strut, relativeDifference(ccx, own, ch));
  EXPECT_LT(strut, 1e-4) << "strut forces, of range";
  // Force summation on lumped grid masses against the stick builder's consistent ones.
  // The mass lumped at the cut grid (a sixth of a 5 in element) is on neither side:
  // the shear's static value misses its weight, 1/6·5·m̄g = 38.4 lbf (1.1 % of V9's
  // range); the moment's arm to it is 0. Its inertia is missing too: the dynamic part
  // differs by its mass times the main gear's acceleration (measured: 0.41 % of range).
  const double m4 = relativeDifference(ccx, own, "M4_aft.fs"), v9 = relativeDifference(ccx, own, "V9_fore.fs");
  const double v9_dyn = relativeDifference(ccx, own, "V9_fore.fs", true);
  const double v9_static = ccx.rows[0][ccx.column("V9_fore.fs")] - own.rows[0][own.column("V9_fore.fs")];
  EXPECT_LT(m4, 2e-4);
  EXPECT_NEAR(v9_static, -5.0 * kMbar * 386.088 / 6, 1e-6 * 5.0 * kMbar * 386.088);
  EXPECT_LT(v9_dyn, 6e-3);
  // Mode displacement from ccx's section forces (nodal values of its B32R elements)
  // against the Hermite elements' k_e·u_e.
  std::printf("ccx beam against taxidyn's 240-element beam: strut forces %.2e, M4_aft.fs %.2e, V9_fore.fs %.2e "
              "(static %.4g lbf; dynamic %.2e) of range\n", strut, m4, v9, v9_static, v9_dyn);
  const auto md = taxidyn::testing::runToMemory(config::loadConfig((*dir_ / "ccx_md.toml").string()));
  const double m4_md = relativeDifference(md, own, "M4_aft.md");
  std::printf("md: M4_aft %.2e of range\n", m4_md);
  EXPECT_LT(m4_md, 1e-3);
}

// The modal loads md is made of, per mode, against the continuum beam: ccx's section
// forces at the grid, M = EI·φ″(300) and, on the free body beyond x = 400, V = −EI·φ‴.
// (taxidyn's own Hermite beam has the shear constant over each element: its md shear
// at x = 400 is 1 % to 25 % off in modes 1 to 12 with 240 elements, so the run's V5_aft.md
// is compared with the continuum here, not with it.)
TEST_F(CalculixBeam240, ModalSectionForcesMatchTheContinuum) {
  const run::Model m = run::buildModel(config::loadConfig((*dir_ / "ccx_md.toml").string()));
  const structure::ModalModel& mm = m.modes;
  int cm = -1, cv = -1;
  for (int c = 0; c < mm.channels(); ++c) {
    if (mm.channel_names[c] == "M4_aft.md") cm = c;
    if (mm.channel_names[c] == "V5_aft.md") cv = c;
  }
  ASSERT_GE(cm, 0);
  ASSERT_GE(cv, 0);
  for (int n = 1; n <= 8; ++n) {
    const double b = betaL(n), k = b / kL, norm = std::sqrt(kMbar * kL);
    const double sigma = (std::cosh(b) - std::cos(b)) / (std::sinh(b) - std::sin(b));
    auto d2 = [&](double x) { return k * k * (std::cosh(k * x) - std::cos(k * x) - sigma * (std::sinh(k * x) - std::sin(k * x))); };
    auto d3 = [&](double x) { return k * k * k * (std::sinh(k * x) + std::sin(k * x) - sigma * (std::cosh(k * x) - std::cos(k * x))); };
    // The largest |EI·φ″| and |EI·φ‴| along the beam, for the tolerance.
    double mmax = 0, vmax = 0;
    for (int i = 0; i <= 1200; ++i) {
      mmax = std::max(mmax, std::abs(kEI * d2(i * 1.0) / norm));
      vmax = std::max(vmax, std::abs(kEI * d3(i * 1.0) / norm));
    }
    EXPECT_NEAR(mm.map_q(cm, 1 + n), kEI * d2(300.0) / norm, 1e-3 * mmax) << "mode " << n;
    EXPECT_NEAR(mm.map_q(cv, 1 + n), -kEI * d3(400.0) / norm, 1e-3 * vmax) << "mode " << n;
  }
}

}  // namespace

namespace {

// A stick model both ways: the engine's stick builder and CalculiX (B32R beams with
// pipe sections, whose EI, GJ and polar inertia are exact for a tube, and *MASS point
// masses), the layout and gears of configs/stick-demo.toml (a fuselage along x, a wing
// along y at x = 420, engines on the wing, three gears). Every member is divided into
// `kDivisions` elements in both, so both are converged alike.
constexpr int kDivisions = 4;
// ν = 0 (G = E/2): the in-plane DOFs fixed at every node would otherwise hold the
// expanded section's Poisson contraction and stiffen bending by E/(1 − ν²) (measured:
// 7 % in frequency with ν = 0.3, against 0.02 % with ν = 0).
// Slender tubes (radius a fortieth of the members' length at most): the rotary inertia
// of the sections in bending, which ccx's beams have and the stick builder has not,
// lowers a frequency by about (k·r_g)²/2 (k the mode's wave number, r_g the section's
// radius of gyration): 0.9 % in the 8th mode with tubes of twice this radius (measured),
// a quarter of it here. A fictitious material, stiff and dense, keeps the aircraft's
// stiffness and weight.
constexpr double kE = 1.28e9, kG = kE / 2, kWeightDensity = 0.8;  // psi, psi, lbf/in³

struct Pipe {
  double r, t;
  double ri() const { return r - t; }
  double area() const { return M_PI * (r * r - ri() * ri()); }
  double polar() const { return M_PI / 2 * (std::pow(r, 4) - std::pow(ri(), 4)); }  // J = 2I
};

struct Member {
  const char* name;
  int a, b;  // primary node indices (0-based)
  Pipe pipe;
};

struct Primary {
  const char* name;
  double x, y;
};

const Primary kNodes[] = {{"F1", 0, 0},     {"F2", 100, 0},   {"F3", 200, 0},   {"F4", 300, 0},   {"F5", 420, 0},
                          {"F6", 520, 0},   {"F7", 620, 0},   {"F8", 720, 0},   {"F9", 800, 0},   {"WR1", 420, 60},
                          {"WR2", 420, 120}, {"WR3", 420, 180}, {"WR4", 420, 240}, {"WL1", 420, -60}, {"WL2", 420, -120},
                          {"WL3", 420, -180}, {"WL4", 420, -240}};
const Pipe kFuselage{3, 0.25}, kWingInner{2, 0.25}, kWingOuter{1.5, 0.2};
const Member kMembers[] = {{"FE1", 0, 1, kFuselage},   {"FE2", 1, 2, kFuselage},   {"FE3", 2, 3, kFuselage},
                           {"FE4", 3, 4, kFuselage},   {"FE5", 4, 5, kFuselage},   {"FE6", 5, 6, kFuselage},
                           {"FE7", 6, 7, kFuselage},   {"FE8", 7, 8, kFuselage},   {"WR1E", 4, 9, kWingInner},
                           {"WR2E", 9, 10, kWingInner}, {"WR3E", 10, 11, kWingOuter}, {"WR4E", 11, 12, kWingOuter},
                           {"WL1E", 4, 13, kWingInner}, {"WL2E", 13, 14, kWingInner}, {"WL3E", 14, 15, kWingOuter},
                           {"WL4E", 15, 16, kWingOuter}};
const std::pair<int, double> kMasses[] = {{1, 2000}, {2, 1000}, {3, 3000}, {4, 4000}, {5, 1500},
                                          {8, 600}, {10, 2000}, {14, 2000}};  // node, weight [lbf]; the nose gear
// carries 2800 lbf, its stroke well off the top-out stop (a gear chattering on it would
// make the two runs part at the first contact).

// The ccx ids: primary nodes 1..17, then the generated ones from 100001 in member order
// (the deck writer's 2·divisions − 1 per member: midside and division nodes alternate).
long generatedId(int member, int i) { return 100001 + member * (2 * kDivisions - 1) + (i - 1); }

std::string stickStructure() {
  std::string nodes = "nodes = [\n", elements = "elements = [\n", masses = "masses = [\n";
  for (const Primary& p : kNodes) nodes += "  { name = \"" + std::string(p.name) + "\", x = " + std::to_string(p.x) + ", y = " + std::to_string(p.y) + " },\n";
  for (int m = 0; m < static_cast<int>(std::size(kMembers)); ++m) {
    const Member& mb = kMembers[m];
    const Primary &a = kNodes[mb.a], &b = kNodes[mb.b];
    std::string prev = a.name;
    for (int d = 1; d <= kDivisions; ++d) {
      std::string next = b.name;
      if (d < kDivisions) {
        const double t = static_cast<double>(d) / kDivisions;
        next = "g" + std::to_string(generatedId(m, 2 * d));
        char buf[160];
        std::snprintf(buf, sizeof buf, "  { name = \"%s\", x = %.17g, y = %.17g },\n", next.c_str(), a.x + t * (b.x - a.x),
                      a.y + t * (b.y - a.y));
        nodes += buf;
      }
      const Pipe& p = mb.pipe;
      char buf[320];
      std::snprintf(buf, sizeof buf,
                    "  { name = \"%s_%d\", from = \"%s\", to = \"%s\", ei = %.17g, gj = %.17g, weight_per_length = %.17g, "
                    "polar_inertia = %.17g },\n",
                    mb.name, d, prev.c_str(), next.c_str(), kE * p.polar() / 2, kG * p.polar(), kWeightDensity * p.area(),
                    kWeightDensity / 386.088 * p.polar());
      elements += buf;
      prev = next;
    }
  }
  for (const auto& [n, w] : kMasses)
    masses += "  { name = \"m" + std::to_string(n) + "\", node = \"" + kNodes[n].name + "\", weight = " + std::to_string(w) + " },\n";
  return "type = \"stick\"\ndamping = 0.02\n" + nodes + "]\n" + elements + "]\n" + masses + "]\n";
}

taxidyn::testing::StickDeck stickDeck() {
  taxidyn::testing::StickDeck d;
  for (int i = 0; i < static_cast<int>(std::size(kNodes)); ++i) d.nodes.push_back({i + 1L, kNodes[i].x, kNodes[i].y});
  for (const Member& m : kMembers) {
    taxidyn::testing::StickDeck::Element e;
    e.a = m.a + 1;
    e.b = m.b + 1;
    e.section = "PIPE";
    e.d1 = m.pipe.r;
    e.d2 = m.pipe.t;
    e.E = kE;
    e.G = kG;
    e.density = kWeightDensity / 386.088;
    e.divisions = kDivisions;
    d.elements.push_back(e);
  }
  for (const auto& [n, w] : kMasses) d.masses.push_back({n + 1L, w / 386.088});
  d.modes = 30;
  return d;
}

// The demo's gears, runway, motion and analysis, with `structure` and the wing-root
// and fuselage cuts in `cuts`, fs only.
std::string demoWith(const std::string& structure, const std::string& cuts, bool grids) {
  std::string text = withoutStructure(slurp((fs::path(TAXIDYN_SOURCE_DIR) / "configs/stick-demo.toml").string()));
  text = replaced(text, "recovery = [\"md\", \"fs\"]", "recovery = [\"fs\"]");
  text = replaced(text, "fd_modes = 40", "fd_modes = 25");
  if (grids) {
    text = replaced(text, "node = \"F2\"", "grid = 2");
    text = replaced(text, "node = \"WL1\"", "grid = 14");
    text = replaced(text, "node = \"WR1\"", "grid = 10");
  }
  return text + "\n[structure]\n" + structure + cuts;
}

}  // namespace

TEST(CalculixStickModel, FrequenciesAndWingRootLoadsMatchTheStickBuilder) {
  const fs::path dir = taxidyn::testing::scratchDir("ccxrt_");
  taxidyn::testing::writeStickDeck(dir / "stick.inp", stickDeck());
  ASSERT_TRUE(taxidyn::testing::runCcx(dir, "stick"));
  writeText(dir / "own.toml", demoWith(stickStructure(),
                                       "\n[cut.root_V]\nelement = \"WR2E_1\"\nnode = \"WR1\"\nfree_body = \"element\"\nload = \"shear\"\n"
                                       "\n[cut.root_M]\nelement = \"WR2E_1\"\nnode = \"WR1\"\nfree_body = \"element\"\nload = \"moment\"\n"
                                       "\n[cut.fus_M]\nelement = \"FE4_1\"\nnode = \"F4\"\nfree_body = \"node\"\nload = \"moment\"\n",
                                       false));
  writeText(dir / "ccx.toml", demoWith("type = \"calculix\"\nfrd = \"stick.frd\"\ndat = \"stick.dat\"\ninp = \"stick.inp\"\ndamping = 0.02\n",
                                       "\n[cut.root_V]\ngrid = 10\naxis = \"y\"\nfree_body = \"beyond\"\nload = \"shear\"\n"
                                       "\n[cut.root_M]\ngrid = 10\naxis = \"y\"\nfree_body = \"beyond\"\nload = \"moment\"\n"
                                       "\n[cut.fus_M]\ngrid = 4\naxis = \"x\"\nfree_body = \"behind\"\nload = \"moment\"\n",
                                       true));
  const config::RunConfig own_cfg = config::loadConfig((dir / "own.toml").string());
  const config::RunConfig ccx_cfg = config::loadConfig((dir / "ccx.toml").string());
  const run::Model own = run::buildModel(own_cfg), ccx = run::buildModel(ccx_cfg);
  ASSERT_EQ(own.modes.rigid.size(), 3u);
  ASSERT_EQ(ccx.modes.rigid.size(), 3u);
  // Frequencies: 0.5 % asked; measured 0.23 % (the 8th), the sections' rotary inertia.
  double freq = 0;
  for (int j = 3; j < 11; ++j) freq = std::max(freq, std::abs(ccx.modes.omega(j) / own.modes.omega(j) - 1));
  EXPECT_LT(freq, 3e-3) << "first 8 flexible frequencies";
  const auto a = taxidyn::testing::runToMemory(ccx_cfg), b = taxidyn::testing::runToMemory(own_cfg);
  double strut = 0;
  for (const char* g : {"nose.strut_force", "main_left.strut_force", "main_right.strut_force"})
    strut = std::max(strut, relativeDifference(a, b, g));
  EXPECT_LT(strut, 1e-3);
  // Wing-root loads, 1e-2 of range asked. The moments: measured 3.6e-3 (wing root) and
  // 1.2e-3 (fuselage). The shear's free body lacks the mass lumped at the cut grid WR1,
  // a sixth of a 15 in element of the inner wing: its weight exactly in the static
  // value, its inertia in the rest (measured 0.79 % of range).
  const double m = relativeDifference(a, b, "root_M.fs"), f = relativeDifference(a, b, "fus_M.fs");
  const double v = relativeDifference(a, b, "root_V.fs", true);
  EXPECT_LT(m, 5e-3);
  EXPECT_LT(f, 5e-3);
  EXPECT_LT(v, 1e-2);
  const double lumped = kWeightDensity * kWingInner.area() * 15.0 / 6;
  EXPECT_NEAR(a.rows[0][a.column("root_V.fs")] - b.rows[0][b.column("root_V.fs")], -lumped, 1e-6 * lumped);
  std::printf("ccx stick model against the stick builder: frequencies 1-8 %.2e; of range: strut forces %.2e, "
              "wing root M %.2e, V %.2e (dynamic part), fuselage M %.2e\n", freq, strut, m, v, f);
}
