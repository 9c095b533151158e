// readCalculix: the reference beam and a stick model through real ccx, the golden files
// of tests/import/data/ccx without ccx, and every kind of bad input.
#include "taxidyn/import/calculix.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "support/ccx_decks.hpp"
#include "support/cli_helpers.hpp"
#include "taxidyn/common/error.hpp"

namespace {

namespace fs = std::filesystem;
using taxidyn::ConfigError;
using taxidyn::import::CalculixFiles;
using taxidyn::import::readCalculix;
using namespace taxidyn::structure::fe;
using taxidyn::testing::kBeamEI;
using taxidyn::testing::kBeamLength;
using taxidyn::testing::kBeamMassPerLength;

// Records the whole stream and every breach of the sink's call order.
struct Recorder : ImportSink {
  struct Mode {
    int number = 0;
    double frequency = 0;
    std::map<long, std::array<double, 3>> t;    // T1, T2, T3 by grid
    std::map<long, std::array<double, 3>> sf;   // shear, moment, torsion by grid
    bool rotations = false;
  };
  Mesh model;  // what mesh() gave
  int mesh_calls = 0, end_calls = 0;
  bool open = false;
  std::vector<Mode> modes;
  std::vector<const char*> breaches;  // not std::string: GCC 12 misreads push_back of a literal (-Wstringop-overread)

  void mesh(const Mesh& m) override {
    if (mesh_calls++ || !modes.empty()) breaches.push_back("mesh not first or twice");
    model = m;
  }
  void beginMode(int number, double f) override {
    if (open || !mesh_calls || end_calls) breaches.push_back("beginMode out of order");
    open = true;
    modes.push_back({number, f, {}, {}, false});
  }
  void gridValue(long g, double t1, double t2, double t3, double r1, double r2, bool rot) override {
    if (!open || !modes.back().sf.empty()) breaches.push_back("gridValue out of order");
    if (!modes.back().t.emplace(g, std::array{t1, t2, t3}).second) breaches.push_back("grid twice");
    if (rot || r1 != 0 || r2 != 0) modes.back().rotations = true;
  }
  void sectionForce(long g, double v, double m, double t) override {
    if (!open) breaches.push_back("sectionForce outside a mode");
    if (!modes.back().sf.emplace(g, std::array{v, m, t}).second) breaches.push_back("section force twice");
  }
  void endMode() override {
    if (!open) breaches.push_back("endMode outside a mode");
    open = false;
  }
  void end() override {
    if (open || end_calls++) breaches.push_back("end out of order");
  }
  const Grid& grid(long id) const {
    for (const Grid& g : model.grids)
      if (g.id == id) return g;
    throw std::runtime_error("no grid " + std::to_string(id));
  }
};

Recorder read(const CalculixFiles& files) {
  Recorder r;
  readCalculix(files, r);
  EXPECT_TRUE(r.breaches.empty()) << r.breaches.front();
  EXPECT_EQ(r.end_calls, 1);
  return r;
}

fs::path golden(const std::string& name) { return fs::path(TAXIDYN_SOURCE_DIR) / "tests/import/data/ccx" / name; }

// The continuum free-free beam: β_n·L and the mode shape's derivatives.
double betaL(int n) {
  static const double table[] = {4.73004074, 7.85320462, 10.9956078, 14.1371655, 17.2787597};
  return n <= 5 ? table[n - 1] : (2 * n + 1) * std::numbers::pi / 2;
}
double continuumHz(int n) {
  const double b = betaL(n) / kBeamLength;
  return b * b * std::sqrt(kBeamEI / kBeamMassPerLength) / (2 * std::numbers::pi);
}
// d-th derivative of cosh βx + cos βx − σ(sinh βx + sin βx), unit modal mass (m̄).
double continuumShape(int n, double x, int d) {
  const double bl = betaL(n), b = bl / kBeamLength;
  const double sigma = (std::cosh(bl) - std::cos(bl)) / (std::sinh(bl) - std::sin(bl));
  const auto raw = [&](double s, int k) {
    const double ch = std::cosh(b * s), sh = std::sinh(b * s), c = std::cos(b * s), sn = std::sin(b * s);
    const double hyp[2] = {ch, sh}, tri[4] = {c, -sn, -c, sn}, trs[4] = {sn, c, -sn, -c};
    return std::pow(b, k) * (hyp[k % 2] + tri[k % 4] - sigma * (hyp[(k + 1) % 2] + trs[k % 4]));
  };
  static std::map<int, double> norm;
  if (!norm.count(n)) {  // ∫ m̄ φ² dx by Simpson's rule
    const int m = 20000;
    double s = 0;
    for (int i = 0; i <= m; ++i) {
      const double w = i == 0 || i == m ? 1 : (i % 2 ? 4 : 2), v = raw(kBeamLength * i / m, 0);
      s += w * v * v;
    }
    norm[n] = 1 / std::sqrt(kBeamMassPerLength * s * kBeamLength / (3 * m));
  }
  return norm[n] * raw(x, d);
}

double maxAbs(const std::map<long, std::array<double, 3>>& v, int c) {
  double m = 0;
  for (const auto& [g, a] : v) m = std::max(m, std::abs(a[static_cast<std::size_t>(c)]));
  return m;
}

// Modes below 0.01 Hz (rigid) and the others that bend (|T3| > |T1|, |T2|: not in plane).
struct Split {
  std::vector<const Recorder::Mode*> rigid, flexible;
};
Split split(const Recorder& r) {
  Split s;
  for (const auto& m : r.modes) {
    if (std::abs(m.frequency) < 0.01)
      s.rigid.push_back(&m);
    else if (maxAbs(m.t, 2) > std::max(maxAbs(m.t, 0), maxAbs(m.t, 1)))
      s.flexible.push_back(&m);
  }
  return s;
}

// Least-squares fit of w over the grids by the columns of `basis` (1, x, y, ...):
// the residual's largest magnitude relative to max|w|, and the coefficients.
double fitResidual(const Recorder& r, const Recorder::Mode& m, int columns, Eigen::VectorXd* coef = nullptr) {
  Eigen::MatrixXd a(static_cast<Eigen::Index>(m.t.size()), columns);
  Eigen::VectorXd w(a.rows());
  Eigen::Index i = 0;
  for (const auto& [g, v] : m.t) {
    const Grid& p = r.grid(g);
    const double row[3] = {1, p.x, p.y};
    for (int c = 0; c < columns; ++c) a(i, c) = row[c];
    w(i++) = v[2];
  }
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(w);
  if (coef) *coef = c;
  return (a * c - w).cwiseAbs().maxCoeff() / w.cwiseAbs().maxCoeff();
}

double massSum(const Mesh& m) {
  double s = 0;
  for (const auto& p : m.masses) s += p.mass;
  return s;
}

// ----------------------------------------------------------------------------------
// Through real ccx.

TEST(CalculixCcx, ReferenceBeam240ElementsMatchesTheContinuum) {
  const fs::path dir = taxidyn::testing::scratchDir("ccx_");
  taxidyn::testing::writeBeamDeck(dir / "beam.inp", 240, 20);
  ASSERT_TRUE(taxidyn::testing::runCcx(dir, "beam"));
  const Recorder r = read({(dir / "beam.frd").string(), (dir / "beam.dat").string(), (dir / "beam.inp").string()});

  ASSERT_EQ(r.model.grids.size(), 481u);
  ASSERT_EQ(r.modes.size(), 20u);
  const Split s = split(r);
  ASSERT_EQ(s.rigid.size(), 2u);
  ASSERT_GE(s.flexible.size(), 16u);
  for (int n = 1; n <= 16; ++n) {
    const double err = s.flexible[static_cast<std::size_t>(n - 1)]->frequency / continuumHz(n) - 1;
    EXPECT_LT(std::abs(err), n <= 8 ? 2e-4 : 5e-4) << "flexible mode " << n;
  }
  // The rigid modes span w = a + b·x: each fits it, and together they are independent.
  Eigen::Matrix2d span;
  for (int k = 0; k < 2; ++k) {
    Eigen::VectorXd c;
    EXPECT_LT(fitResidual(r, *s.rigid[static_cast<std::size_t>(k)], 2, &c), 1e-5);
    span.col(k) = Eigen::Vector2d(c(0), c(1) * kBeamLength / 2);
  }
  EXPECT_GT(std::abs(span.determinant()), 1e-3 * span.col(0).norm() * span.col(1).norm());
  EXPECT_FALSE(r.modes[0].rotations);  // ccx writes no rotations for beam nodes (OUTPUT=2D)

  // The lumped masses: m̄·L, centred at L/2.
  double first = 0, ixx = 0, iyy = 0;
  for (const auto& p : r.model.masses) {
    first += p.mass * r.grid(p.grid).x;
    ixx += p.ixx, iyy += p.iyy;
  }
  EXPECT_NEAR(massSum(r.model) / (kBeamMassPerLength * kBeamLength), 1, 1e-12);
  EXPECT_NEAR(first / massSum(r.model) / (kBeamLength / 2), 1, 1e-12);
  EXPECT_NEAR(ixx / (kBeamMassPerLength * kBeamLength / 6), 1, 1e-12);  // ρ·J·L, J = 1·1·(1 + 1)/12
  EXPECT_EQ(iyy, 0);
  EXPECT_TRUE(r.model.unseen_mass.empty());

  // Modal moment and shear of flexible mode 1 against EI·w″ and EI·w‴ of the continuum
  // mode (its sign taken from w at the nose).
  const auto& m1 = *s.flexible[0];
  const double sign = m1.t.at(1)[2] * continuumShape(1, 0, 0) > 0 ? 1 : -1;
  double mmax = 0, vmax = 0;
  for (const auto& [g, v] : m1.sf) {
    mmax = std::max(mmax, std::abs(kBeamEI * continuumShape(1, r.grid(g).x, 2)));
    vmax = std::max(vmax, std::abs(kBeamEI * continuumShape(1, r.grid(g).x, 3)));
  }
  ASSERT_EQ(m1.sf.size(), 481u);
  const long mid = 241, quarter = 121;  // x = 600, 300
  EXPECT_NEAR(m1.sf.at(mid)[1], sign * kBeamEI * continuumShape(1, 600, 2), 1e-3 * mmax);
  EXPECT_NEAR(m1.sf.at(quarter)[0], sign * kBeamEI * continuumShape(1, 300, 3), 1e-3 * vmax);
  EXPECT_NEAR(m1.sf.at(quarter)[1], sign * kBeamEI * continuumShape(1, 300, 2), 1e-3 * mmax);
  EXPECT_LT(maxAbs(m1.sf, 2), 1e-6 * mmax);  // no torsion in planar bending
}

// The planar stick model: fuselage along x, a wing along y (PIPE), point masses.
taxidyn::testing::StickDeck stickModel(int modes) {
  taxidyn::testing::StickDeck d;
  d.nodes = {{1, 0, 0}, {2, 250, 0}, {3, 500, 0}, {4, 750, 0}, {5, 1000, 0}, {6, 500, 200}, {7, 500, 400}};
  for (long a = 1; a < 5; ++a) {
    taxidyn::testing::StickDeck::Element e;
    e.a = a, e.b = a + 1, e.d1 = 20, e.d2 = 30, e.E = 1e7, e.G = 4e6, e.density = 1e-4, e.divisions = 2;
    d.elements.push_back(e);
  }
  for (long a : {3, 6}) {
    taxidyn::testing::StickDeck::Element e;
    e.a = a, e.b = a == 3 ? 6 : 7, e.section = "PIPE", e.d1 = 10, e.d2 = 1, e.E = 1e7, e.nu = 0.3, e.density = 2e-4;
    e.divisions = 2;
    d.elements.push_back(e);
  }
  d.masses = {{1, 0.5}, {7, 0.25}};
  d.modes = modes;
  return d;
}

TEST(CalculixCcx, StickModelMassesAndRigidModes) {
  const fs::path dir = taxidyn::testing::scratchDir("ccx_");
  taxidyn::testing::writeStickDeck(dir / "stick.inp", stickModel(10));
  ASSERT_TRUE(taxidyn::testing::runCcx(dir, "stick"));
  const Recorder r = read({(dir / "stick.frd").string(), (dir / "stick.dat").string(), (dir / "stick.inp").string()});
  // Masses: ρ·A·L of the beams and the point masses.
  const double fus = 1e-4 * 20 * 30 * 1000;
  const double ri = 9, pipe_a = std::numbers::pi * (100 - ri * ri), pipe_j = std::numbers::pi / 2 * (1e4 - ri * ri * ri * ri);
  const double wing = 2e-4 * pipe_a * 400;
  EXPECT_NEAR(massSum(r.model) / (fus + wing + 0.75), 1, 1e-12);
  double ixx = 0, iyy = 0;
  for (const auto& p : r.model.masses) ixx += p.ixx, iyy += p.iyy;
  EXPECT_NEAR(ixx / (1e-4 * 20 * 30 * (400 + 900) / 12 * 1000), 1, 1e-12);  // J = a·b·(a² + b²)/12
  EXPECT_NEAR(iyy / (2e-4 * pipe_j * 400), 1, 1e-12);
  EXPECT_EQ(r.model.grids.size(), 7u + 4 * 3 + 2 * 3);
  // Three rigid modes (bounce, pitch, roll) spanning w = a + b·x + c·y.
  const Split s = split(r);
  ASSERT_EQ(s.rigid.size(), 3u);
  for (const auto* m : s.rigid) EXPECT_LT(fitResidual(r, *m, 3), 1e-5);
  ASSERT_FALSE(s.flexible.empty());
  EXPECT_EQ(r.modes[4].sf.size(), r.model.grids.size());  // every grid is a beam node here
}

// The reading speed on a large .frd (2000 × B32R, 100 modes, when TAXIDYN_CCX_SPEED is
// set: about a minute of ccx): prints MB/s.
TEST(CalculixCcx, ReadingSpeedOnALargeFile) {
  if (!std::getenv("TAXIDYN_CCX_SPEED")) GTEST_SKIP() << "set TAXIDYN_CCX_SPEED=1 to run (ccx takes about a minute)";
  const fs::path dir = taxidyn::testing::scratchDir("ccx_");
  taxidyn::testing::writeBeamDeck(dir / "big.inp", 2000, 100);
  ASSERT_TRUE(taxidyn::testing::runCcx(dir, "big"));
  struct Count : ImportSink {
    long values = 0, modes = 0;
    void mesh(const Mesh&) override {}
    void beginMode(int, double) override { ++modes; }
    void gridValue(long, double, double, double, double, double, bool) override { ++values; }
    void sectionForce(long, double, double, double) override { ++values; }
    void endMode() override {}
    void end() override {}
  } sink;
  const auto t0 = std::chrono::steady_clock::now();
  readCalculix({(dir / "big.frd").string(), (dir / "big.dat").string(), (dir / "big.inp").string()}, sink);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double mb = static_cast<double>(fs::file_size(dir / "big.frd")) / 1e6;
  EXPECT_EQ(sink.modes, 100);
  EXPECT_EQ(sink.values, 100 * 2 * 4001);
  std::printf("read %.1f MB in %.3f s: %.0f MB/s\n", mb, s, mb / s);
}

// Writes the golden files of tests/import/data/ccx into a scratch directory (run with
// --gtest_also_run_disabled_tests, then copy beam12.*, stick.*, static.frd).
TEST(CalculixCcx, DISABLED_WriteGoldenFiles) {
  const fs::path dir = taxidyn::testing::scratchDir("ccx_");
  taxidyn::testing::writeBeamDeck(dir / "beam12.inp", 12, 8);
  ASSERT_TRUE(taxidyn::testing::runCcx(dir, "beam12"));
  auto stick = stickModel(6);
  for (auto& e : stick.elements) e.divisions = 1;
  taxidyn::testing::writeStickDeck(dir / "stick.inp", stick);
  ASSERT_TRUE(taxidyn::testing::runCcx(dir, "stick"));
  // A static step: the cantilever of calculix.hpp's hand case.
  {
    std::ofstream f(dir / "static.inp");
    f << "*NODE, NSET=NALL\n";
    for (int i = 0; i < 9; ++i) f << i + 1 << ", " << 150 * i << "., 0., 0.\n";
    f << "*ELEMENT, TYPE=B32R, ELSET=EB\n";
    for (int e = 0; e < 4; ++e) f << e + 1 << ", " << 2 * e + 1 << ", " << 2 * e + 2 << ", " << 2 * e + 3 << "\n";
    f << "*MATERIAL, NAME=M\n*ELASTIC\n3.48e10, 0.3\n*BEAM SECTION, ELSET=EB, MATERIAL=M, SECTION=RECT\n1., 1.\n"
         "0., 1., 0.\n*BOUNDARY\n1, 1, 6\n*STEP\n*STATIC\n*CLOAD\n9, 3, 1.\n9, 4, 10.\n*NODE FILE, OUTPUT=2D\nU\n"
         "*EL FILE, SECTION FORCES\nS\n*END STEP\n";
  }
  ASSERT_TRUE(taxidyn::testing::runCcx(dir, "static"));
  std::printf("golden files in %s\n", dir.c_str());
}

// ----------------------------------------------------------------------------------
// The golden files (generated once by ccx 2.20; no ccx needed).

CalculixFiles beam12() {
  return {golden("beam12.frd").string(), golden("beam12.dat").string(), golden("beam12.inp").string()};
}

TEST(CalculixGolden, Beam12Structure) {
  const Recorder r = read(beam12());
  ASSERT_EQ(r.model.grids.size(), 25u);
  for (std::size_t i = 0; i < 25; ++i) {
    EXPECT_EQ(r.model.grids[i].id, static_cast<long>(i + 1));
    EXPECT_NEAR(r.model.grids[i].x, 50.0 * static_cast<double>(i), 1e-9);
  }
  ASSERT_EQ(r.modes.size(), 8u);
  for (std::size_t k = 0; k < r.modes.size(); ++k) {
    const auto& m = r.modes[k];
    EXPECT_EQ(m.number, static_cast<int>(k + 1));
    EXPECT_EQ(m.t.size(), 25u);
    EXPECT_EQ(m.sf.size(), 25u);
    EXPECT_FALSE(m.rotations);
    EXPECT_LT(maxAbs(m.t, 1), 1e-20 * maxAbs(m.t, 2)) << "UY is fixed";
  }
  // 25 lumped masses: 1/6, 2/3, 1/6 of each element's m̄·L, twice 1/6 at shared ends.
  ASSERT_EQ(r.model.masses.size(), 25u);
  const double me = kBeamMassPerLength * 100;
  EXPECT_NEAR(r.model.masses[0].mass, me / 6, 1e-15 * me);
  EXPECT_NEAR(r.model.masses[1].mass, me * 2 / 3, 1e-15 * me);
  EXPECT_NEAR(r.model.masses[2].mass, me / 3, 1e-15 * me);
  EXPECT_NEAR(massSum(r.model) / (kBeamMassPerLength * kBeamLength), 1, 1e-12);
}

TEST(CalculixGolden, Beam12FrequenciesWithinTheMeasuredDiscretizationError) {
  const Recorder r = read(beam12());
  const Split s = split(r);
  ASSERT_EQ(s.rigid.size(), 2u);
  ASSERT_EQ(s.flexible.size(), 6u);
  // 12 × B32R against the continuum, measured: +0.0056 %, +0.049 %, +0.19 %, +0.50 %,
  // +1.08 %, +2.04 % (flexible modes 1–6, all stiffer); bounds 1.5 × these.
  const double bound[6] = {8.4e-5, 7.4e-4, 2.8e-3, 7.4e-3, 1.6e-2, 3.1e-2};
  for (int n = 1; n <= 6; ++n) {
    const double err = s.flexible[static_cast<std::size_t>(n - 1)]->frequency / continuumHz(n) - 1;
    EXPECT_LT(std::abs(err), bound[n - 1]) << "flexible mode " << n << ": " << err;
    EXPECT_GT(err, 0) << "measured stiffer at this mesh (240 elements come out slightly softer)";
  }
  for (const auto* m : s.rigid) EXPECT_LT(fitResidual(r, *m, 2), 1e-5);
}

TEST(CalculixGolden, FrequenciesComeFromTheDatWhenGivenAndFromTheFrdOtherwise) {
  const Recorder with = read(beam12());
  const Recorder without = read({golden("beam12.frd").string(), "", ""});
  ASSERT_EQ(with.modes.size(), without.modes.size());
  for (std::size_t k = 2; k < with.modes.size(); ++k)  // flexible: 6 digits at least agree
    EXPECT_NEAR(with.modes[k].frequency / without.modes[k].frequency, 1, 1e-5);
  EXPECT_TRUE(without.model.masses.empty());
  // Without the .inp every grid's section force is taken with 2 = up (s = +1): as with it.
  EXPECT_EQ(with.modes[3].sf, without.modes[3].sf);
}

TEST(CalculixGolden, StickModel) {
  const Recorder r = read({golden("stick.frd").string(), golden("stick.dat").string(), golden("stick.inp").string()});
  EXPECT_EQ(r.modes.size(), 6u);
  EXPECT_EQ(split(r).rigid.size(), 3u);
  EXPECT_EQ(r.model.grids.size(), 7u + 4 + 2);
  const double ri = 9, pipe_a = std::numbers::pi * (100 - ri * ri);
  EXPECT_NEAR(massSum(r.model) / (1e-4 * 600 * 1000 + 2e-4 * pipe_a * 400 + 0.75), 1, 1e-12);
}

// ----------------------------------------------------------------------------------
// Masses from decks the test writes (the golden .frd's 25 nodes).

// The golden beam's 25 nodes as *NODE lines.
std::string beamNodes() {
  std::string s = "*NODE, NSET=NALL\n";
  for (int i = 0; i < 25; ++i) s += std::to_string(i + 1) + ", " + std::to_string(50 * i) + ".0, 0., 0.\n";
  return s;
}

void writeText(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

TEST(CalculixMasses, B31PipeSplitsHalfAndHalfWithTheExactPolarMoment) {
  const fs::path dir = taxidyn::testing::scratchDir("ccx_");
  std::string deck = "** B31 elements, PIPE section, a point mass; keywords in mixed case\n" + beamNodes() +
                     "*Element, type=b31, elset=Beam\n";
  for (int e = 0; e < 24; ++e) deck += std::to_string(e + 1) + ", " + std::to_string(e + 1) + ", " + std::to_string(e + 2) + "\n";
  deck += "*ELEMENT, TYPE=MASS, ELSET=PM\n100, 13\n*mass, elset=pm\n2.5\n"
          "*MATERIAL, NAME=Steel\n*DENSITY\n7.5e-4\n"
          "*BEAM SECTION, ELSET=BEAM, MATERIAL=STEEL,\n SECTION=PIPE\n3., 0.5\n0., 1., 0.\n";
  writeText(dir / "b31.inp", deck);
  const Recorder r = read({golden("beam12.frd").string(), "", (dir / "b31.inp").string()});
  const double a = std::numbers::pi * (9 - 6.25), j = std::numbers::pi / 2 * (81 - 6.25 * 6.25);
  const double me = 7.5e-4 * a * 50;  // per element
  ASSERT_EQ(r.model.masses.size(), 25u);
  EXPECT_NEAR(r.model.masses[0].mass, me / 2, 1e-14 * me);
  EXPECT_NEAR(r.model.masses[1].mass, me, 1e-14 * me);
  EXPECT_NEAR(r.model.masses[12].mass, me + 2.5, 1e-14 * me);
  EXPECT_NEAR(r.model.masses[24].ixx, 7.5e-4 * j * 50 / 2, 1e-14 * me);
  EXPECT_EQ(r.model.masses[24].iyy, 0);
}

TEST(CalculixMasses, WhatCannotBeLumpedIsNamedWithFileAndLine) {
  const fs::path dir = taxidyn::testing::scratchDir("ccx_");
  const std::string deck = beamNodes() +
                           "*NODE\n1000, 0., 0., 1.\n1001, 0., 1., 1.\n1002, 1., 0., 1.\n1003, 0., 0., 2.\n"
                           "*ELEMENT, TYPE=C3D4, ELSET=SOLID\n500, 1000, 1001, 1002, 1003\n"
                           "*MATERIAL, NAME=AL\n*DENSITY\n2.5e-4\n"
                           "*SOLID SECTION, ELSET=SOLID, MATERIAL=AL\n"
                           "*INCLUDE, INPUT=more.inp\n";
  writeText(dir / "solid.inp", deck);
  const Recorder r = read({golden("beam12.frd").string(), "", (dir / "solid.inp").string()});
  ASSERT_EQ(r.model.unseen_mass.size(), 2u);
  const std::string file = (dir / "solid.inp").string();
  EXPECT_NE(r.model.unseen_mass[0].find("*INCLUDE, INPUT=more.inp (" + file + ":38)"), std::string::npos)
      << r.model.unseen_mass[0];
  EXPECT_NE(r.model.unseen_mass[1].find("*SOLID SECTION, ELSET=SOLID (" + file + ":37)"), std::string::npos)
      << r.model.unseen_mass[1];
  EXPECT_TRUE(r.model.masses.empty());
}

// ----------------------------------------------------------------------------------
// Bad input: a ConfigError naming the file, the line and what was expected.

std::vector<std::string> linesOf(const fs::path& p) {
  std::vector<std::string> out;
  std::ifstream f(p);
  for (std::string l; std::getline(f, l);) out.push_back(l);
  return out;
}
void writeLines(const fs::path& p, const std::vector<std::string>& lines) {
  std::ofstream f(p, std::ios::binary);
  for (const auto& l : lines) f << l << "\n";
}
// The index of the `nth` (0-based) line at or after `from` that starts with `prefix`.
std::size_t find(const std::vector<std::string>& lines, const std::string& prefix, int nth = 0, std::size_t from = 0) {
  for (std::size_t i = from; i < lines.size(); ++i)
    if (lines[i].starts_with(prefix) && nth-- == 0) return i;
  ADD_FAILURE() << "no line " << prefix;
  return 0;
}

// readCalculix's ConfigError for `files`: its file, key ("line N" or "") and detail.
ConfigError failure(const CalculixFiles& files) {
  Recorder r;
  try {
    readCalculix(files, r);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError";
  return ConfigError("", "", "");
}

void expectRefused(const CalculixFiles& files, const std::string& file, long line, const std::string& phrase) {
  const ConfigError e = failure(files);
  EXPECT_EQ(e.file(), file);
  EXPECT_EQ(e.key(), line > 0 ? "line " + std::to_string(line) : std::string());
  EXPECT_NE(e.detail().find(phrase), std::string::npos) << e.what();
  EXPECT_NE(e.detail().find("expected"), std::string::npos) << e.what();
}
// The call's line in failure messages.
#define EXPECT_REFUSED(...)         \
  do {                              \
    SCOPED_TRACE("EXPECT_REFUSED"); \
    expectRefused(__VA_ARGS__);     \
  } while (0)

class CalculixBad : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = taxidyn::testing::scratchDir("ccx_");
    frd = linesOf(golden("beam12.frd"));
    dat = linesOf(golden("beam12.dat"));
  }
  // The edited .frd (and the golden .dat unless `with_dat` is false) read.
  CalculixFiles files(bool with_dat = true) {
    writeLines(dir / "bad.frd", frd);
    writeLines(dir / "bad.dat", dat);
    return {(dir / "bad.frd").string(), with_dat ? (dir / "bad.dat").string() : "", ""};
  }
  std::string path(const char* name) { return (dir / name).string(); }
  fs::path dir;
  std::vector<std::string> frd, dat;
};

TEST_F(CalculixBad, ShortNodeNumbersReadAsLongOnes) {
  // Format flag 0: node numbers in 5 columns (ccx writes 10, flag 1).
  for (auto& l : frd) {
    if (l.starts_with(" -1") || l.starts_with(" -2")) l.erase(3, 5);
    if (l.starts_with("    2C") || l.starts_with("    3C")) l[73] = '0';
    if (l.starts_with("  100CL")) l[74] = '0';
  }
  Recorder shorter;
  readCalculix(files(), shorter);
  const Recorder longer = read(beam12());
  ASSERT_EQ(shorter.modes.size(), longer.modes.size());
  for (std::size_t k = 0; k < longer.modes.size(); ++k) {
    EXPECT_EQ(shorter.modes[k].t, longer.modes[k].t);
    EXPECT_EQ(shorter.modes[k].sf, longer.modes[k].sf);
  }
}

TEST_F(CalculixBad, SecondBlockOfAModeFoundByFuzzing) {
  // A mode's STRESS block twice (fuzz_frd: the section forces came twice per grid).
  const std::size_t a = find(frd, "    1PSTEP", 1), b = find(frd, "    1PSTEP", 2);
  const std::vector<std::string> stress(frd.begin() + static_cast<long>(a), frd.begin() + static_cast<long>(b));
  frd.insert(frd.begin() + static_cast<long>(b), stress.begin(), stress.end());
  EXPECT_REFUSED(files(), path("bad.frd"), b + 8, "second STRESS block for mode 1; expected one");
  frd = linesOf(golden("beam12.frd"));
  const std::size_t d = find(frd, "    1PSTEP", 0);
  const std::vector<std::string> disp(frd.begin() + static_cast<long>(d), frd.begin() + static_cast<long>(a));
  frd.insert(frd.begin() + static_cast<long>(a), disp.begin(), disp.end());
  EXPECT_REFUSED(files(), path("bad.frd"), a + 8, "second DISP block for mode 1; expected one");
}

TEST_F(CalculixBad, StaticStep) {
  const auto lines = linesOf(golden("static.frd"));
  EXPECT_REFUSED(CalculixFiles{golden("static.frd").string(), "", ""}, golden("static.frd").string(),
                 find(lines, "  100CL") + 1, "static step");
}

TEST_F(CalculixBad, NoModes) {
  const std::size_t first = find(frd, "    1PSTEP");
  frd.resize(first);
  frd.push_back(" 9999");
  EXPECT_REFUSED(files(false), path("bad.frd"), first + 1, "no mode");
}

TEST_F(CalculixBad, ModeMissingANodeEarlierModesHad) {
  const std::size_t disp2 = find(frd, " -4  DISP", 1);
  const std::size_t node7 = find(frd, " -1         7", 0, disp2);
  frd.erase(frd.begin() + static_cast<long>(node7));
  const std::size_t end = find(frd, " -3", 0, disp2);
  EXPECT_REFUSED(files(), path("bad.frd"), end + 1, "without node 7, which earlier modes have");
}

TEST_F(CalculixBad, DuplicateNodes) {
  const std::size_t n3 = find(frd, " -1         3");  // in the node block
  frd[n3].replace(3, 10, "         2");
  EXPECT_REFUSED(files(), path("bad.frd"), n3 + 1, "node 2 again (first at line " + std::to_string(n3) + ")");
  frd = linesOf(golden("beam12.frd"));
  const std::size_t disp = find(frd, " -4  DISP", 2);
  const std::size_t d3 = find(frd, " -1         3", 0, disp);
  frd[d3].replace(3, 10, "         2");
  EXPECT_REFUSED(files(), path("bad.frd"), d3 + 1, "node 2 twice");
}

TEST_F(CalculixBad, NonFiniteFields) {
  const std::size_t disp = find(frd, " -4  DISP", 3);
  const std::size_t d5 = find(frd, " -1         5", 0, disp);
  for (const char* v : {"         NaN", "     1.0E400", "        -inf"}) {
    frd = linesOf(golden("beam12.frd"));
    frd[d5].replace(37, 12, v);
    EXPECT_REFUSED(files(), path("bad.frd"), d5 + 1, "columns 38–49; expected a finite number");
  }
  frd[d5].replace(37, 12, "   1.2.3E+00");
  EXPECT_REFUSED(files(), path("bad.frd"), d5 + 1, "expected a number");
}

TEST_F(CalculixBad, TruncatedFiles) {
  const std::size_t disp = find(frd, " -4  DISP", 4);
  const std::size_t d9 = find(frd, " -1         9", 0, disp);
  frd.resize(d9 + 1);  // inside a block
  EXPECT_REFUSED(files(), path("bad.frd"), d9 + 1, "in a result block; expected its end (-3)");
  frd = linesOf(golden("beam12.frd"));
  frd.resize(find(frd, " -3", 0, disp) + 1);  // between blocks
  EXPECT_REFUSED(files(), path("bad.frd"), static_cast<long>(frd.size()), "expected 9999");
  frd = linesOf(golden("beam12.frd"));
  frd.resize(find(frd, " -1        10"));  // inside the node block
  EXPECT_REFUSED(files(), path("bad.frd"), static_cast<long>(frd.size()), "in the node block");
}

TEST_F(CalculixBad, ModeCountsOfDatAndFrdDiffer) {
  const std::size_t row8 = find(dat, "      8  ");
  dat.erase(dat.begin() + static_cast<long>(row8));
  EXPECT_REFUSED(files(), path("bad.frd"), find(frd, "  100CL  108") + 1, "has 7 eigenvalues");
  dat = linesOf(golden("beam12.dat"));
  dat.insert(dat.begin() + static_cast<long>(row8) + 1, "      9   0.2000000E+06   0.1000000E+03   0.1000000E+02   0.0000000E+00");
  EXPECT_REFUSED(files(), path("bad.frd"), static_cast<long>(find(frd, " 9999") + 1), "got 8 modes, but");
}

TEST_F(CalculixBad, FrequenciesOfDatAndFrdDisagree) {
  const std::size_t row5 = find(dat, "      5  ");
  dat[row5].replace(9, 14, "0.9000000E+03");
  EXPECT_REFUSED(files(), path("bad.frd"), find(frd, "  100CL  105") + 1, "agree");
}

TEST_F(CalculixBad, NegativeEigenvalueGivesANegativeFrequency) {
  const std::size_t row1 = find(dat, "      1  ");
  dat[row1].replace(9, 15, "-0.4000000E-04");
  const std::size_t cl = find(frd, "  100CL  101");
  for (std::size_t i = cl; i < frd.size(); ++i)
    if (frd[i].starts_with("  100CL  101")) frd[i].replace(12, 12, " 0.00000E+00");
  Recorder r;
  readCalculix(files(), r);
  EXPECT_NEAR(r.modes[0].frequency, -std::sqrt(4e-5) / (2 * std::numbers::pi), 1e-15);
}

TEST_F(CalculixBad, ModeNumbersThatDoNotIncrease) {
  // A second *FREQUENCY step's modes restart at 1.
  const std::size_t cl = find(frd, "  100CL  103");
  for (std::size_t i = cl; i < frd.size() && !frd[i].starts_with("  100CL  104"); ++i)
    if (frd[i].starts_with("  100CL  103")) frd[i].replace(58, 5, "    1");
  EXPECT_REFUSED(files(false), path("bad.frd"), cl + 1, "expected increasing mode numbers");
}

TEST_F(CalculixBad, EmptyDirectoryAndMissingFiles) {
  writeText(dir / "empty", "");
  fs::create_directories(dir / "sub");
  const std::string good = golden("beam12.frd").string();
  EXPECT_REFUSED(CalculixFiles{path("empty"), "", ""}, path("empty"), 0, "empty file");
  EXPECT_REFUSED(CalculixFiles{path("sub"), "", ""}, path("sub"), 0, "directory");
  EXPECT_REFUSED(CalculixFiles{path("nothing.frd"), "", ""}, path("nothing.frd"), 0, "cannot be opened");
  EXPECT_REFUSED((CalculixFiles{good, path("empty"), ""}), path("empty"), 0, "empty file");
  EXPECT_REFUSED((CalculixFiles{good, path("sub"), ""}), path("sub"), 0, "directory");
  EXPECT_REFUSED((CalculixFiles{good, "", path("empty")}), path("empty"), 0, "empty file");
  EXPECT_REFUSED((CalculixFiles{good, "", path("nothing.inp")}), path("nothing.inp"), 0, "cannot be opened");
}

TEST_F(CalculixBad, DatWithoutEigenvalues) {
  writeText(dir / "x.dat", "just text\n");
  EXPECT_REFUSED((CalculixFiles{golden("beam12.frd").string(), path("x.dat"), ""}), path("x.dat"), 1, "no eigenvalue table");
}

TEST_F(CalculixBad, RecordsThatAreNotFrd) {
  frd.insert(frd.begin() + 3, "hello");
  EXPECT_REFUSED(files(), path("bad.frd"), 4, "expected a record of a .frd file");
  frd = linesOf(golden("beam12.frd"));
  const std::size_t n4 = find(frd, " -1         4");
  frd[n4].replace(3, 10, "        x4");
  EXPECT_REFUSED(files(), path("bad.frd"), n4 + 1, "expected a positive integer");
  frd = linesOf(golden("beam12.frd"));
  const std::size_t d = find(frd, " -1         4", 0, find(frd, " -4  DISP"));
  frd[d].resize(30);
  EXPECT_REFUSED(files(), path("bad.frd"), d + 1, "12-column fields");
  frd = linesOf(golden("beam12.frd"));
  frd[d].replace(3, 10, "       999");
  EXPECT_REFUSED(files(), path("bad.frd"), d + 1, "not in the node block");
}

TEST_F(CalculixBad, MassOnANodeThatIsNotAGrid) {
  const std::string deck = beamNodes() + "998, 0., 5., 0.\n*ELEMENT, TYPE=MASS, ELSET=PM\n1, 998\n*MASS, ELSET=PM\n1.\n";
  writeText(dir / "m.inp", deck);
  EXPECT_REFUSED((CalculixFiles{golden("beam12.frd").string(), "", path("m.inp")}), path("m.inp"), 29,
                 "node 998 of element 1, which is not in");
}

TEST_F(CalculixBad, DeckOfAnotherModel) {
  std::string deck = "*NODE\n";
  for (int i = 0; i < 24; ++i) deck += std::to_string(i + 1) + ", " + std::to_string(50 * i) + ".0, 0., 0.\n";
  writeText(dir / "a.inp", deck);  // node 25 missing
  const std::size_t n25 = find(frd, " -1        25");
  EXPECT_REFUSED((CalculixFiles{golden("beam12.frd").string(), "", path("a.inp")}), golden("beam12.frd").string(),
                 n25 + 1, "node 25, which");
  deck += "25, 1300., 0., 0.\n";
  writeText(dir / "a.inp", deck);
  EXPECT_REFUSED((CalculixFiles{golden("beam12.frd").string(), "", path("a.inp")}), path("a.inp"), 26,
                 "at a place other than");
}

TEST_F(CalculixBad, DeckErrors) {
  const std::string good = golden("beam12.frd").string();
  const auto refused = [&](const std::string& tail, long line, const std::string& phrase) {
    writeText(dir / "d.inp", beamNodes() + tail);
    EXPECT_REFUSED((CalculixFiles{good, "", path("d.inp")}), path("d.inp"), line, phrase);
  };
  refused("*ELEMENT, TYPE=B31, ELSET=E\n1, 1, 2\n*BEAM SECTION, ELSET=E, MATERIAL=NONE, SECTION=RECT\n1., 1.\n", 29,
          "got MATERIAL=NONE; expected a material the deck defines");
  refused("*ELEMENT, TYPE=B31, ELSET=E\n1, 1, 2\n*MATERIAL, NAME=M\n*DENSITY\nabc\n", 31, "got 'abc' for the density");
  refused("*ELEMENT, TYPE=B31, ELSET=E\n1, 1, 2\n*MATERIAL, NAME=M\n*DENSITY\nnan\n", 31, "expected a finite number");
  refused("*MASS, ELSET=NOWHERE\n1.\n", 27, "got ELSET=NOWHERE");
  refused("5, 0., 0., 0.\n", 27, "node 5 again (first at line 6)");
  // Found by fuzz_frd: an element cut short by the next keyword, a section without dimensions.
  refused("*ELEMENT, TYPE=B32R, ELSET=E\n1, 1, 2,\n*MATERIAL, NAME=M\n*DENSITY\n1.\n"
          "*BEAM SECTION, ELSET=E, MATERIAL=M, SECTION=RECT\n1., 1.\n",
          28, "got 2 nodes for element 1 of type B32R; expected 3");
  refused("*ELEMENT, TYPE=MASS, ELSET=E\n1,\n*MASS, ELSET=E\n1.\n", 28, "got 0 nodes for element 1 of type MASS");
  refused("*ELEMENT, TYPE=B31, ELSET=E\n1, 1, 2\n*MATERIAL, NAME=M\n*BEAM SECTION, ELSET=E, MATERIAL=M, SECTION=RECT\n",
          30, "without its line of dimensions");
}

}  // namespace
