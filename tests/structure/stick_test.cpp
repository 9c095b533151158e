// Stick models (airframe spec §1) against closed forms: a cantilever wing on a massive
// root, a cantilever with a tip mass, torsion shafts, the rigid-body inertias of a
// non-symmetric model, a half-model against its full model, refused structures, and the
// fighter model's sanity figures (fighter-model.md).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "taxidyn/common/error.hpp"
#include "taxidyn/structure/modal_model.hpp"
#include "taxidyn/structure/stick.hpp"

using namespace taxidyn;
using namespace taxidyn::structure;

namespace {

// A stick model by hand: nodes, elements and masses in the order given.
struct Build {
  StickParams p;
  int node(const std::string& name, double x, double y) {
    p.nodes.push_back({name, x, y});
    return static_cast<int>(p.nodes.size()) - 1;
  }
  void element(const std::string& name, int a, int b, double ei, double mbar, double gj = 0, double ip = 0) {
    p.elements.push_back({name, a, b, ei, mbar, gj, ip});
  }
  void mass(const std::string& name, int node, double m, double dx = 0, double dy = 0, double jy = 0, double jx = 0) {
    p.masses.push_back({name, node, m, dx, dy, jy, jx});
  }
};

// Share of a mode's kinetic energy φᵀMφ in the DOFs that `pick(node, dof)` selects.
double energyShare(const StickModel& s, const Eigen::VectorXd& phi, const std::function<bool(int, Dof)>& pick) {
  Eigen::VectorXd part = Eigen::VectorXd::Zero(s.dofs());
  for (int k = 0; k < s.nodes(); ++k) {
    for (Dof d : {Dof::W, Dof::A, Dof::B}) {
      const int i = s.dof(k, d);
      if (i >= 0 && pick(k, d)) part(i) = phi(i);
    }
  }
  return part.dot(s.M() * part) / phi.dot(s.M() * phi);
}

// Frequencies of the flexible modes whose energy share in the picked DOFs exceeds 0.99
// (bending apart from torsion when the two decouple), ascending.
std::vector<double> modesOfKind(const StickModel& s, const ModeShapes& sh, const std::function<bool(int, Dof)>& pick) {
  std::vector<double> w;
  for (int j = 0; j < s.dofs(); ++j) {
    if (sh.kind[j] == ModeKind::Flexible && energyShare(s, sh.phi.col(j), pick) > 0.99) w.push_back(sh.omega(j));
  }
  return w;
}

double rel(double got, double want) { return std::abs(got - want) / std::abs(want); }

// Spectral norm of a symmetric matrix.
double norm2(const Eigen::MatrixXd& a) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(a, Eigen::EigenvaluesOnly).eigenvalues().cwiseAbs().maxCoeff();
}

// ---- The cantilever wing on a massive root (cases 1 and 2) ----------------------------

constexpr double kL = 100.0;      // wing span [length]
constexpr double kEI = 1e8;       // [force·length²]
constexpr double kMbar = 0.02;    // [mass/length]
constexpr double kGJ = 1e9;       // wing torsion: first clamped torsion mode at ~4× the third bending
constexpr double kIp = 0.08;      // [mass·length]
constexpr double kRootRatio = 1e6;  // root mass / (wing + tip mass), root inertias / ((wing + tip mass)·L²)

// A short stiff fuselage F1–R–F2 along x (±10) and a uniform wing along +y from its
// middle node R, where a lumped mass kRootRatio times the wing's (tip mass included), with
// rotary inertias kRootRatio·m·L² in pitch and roll, holds w, a and b: a clamped root in
// the limit (the frequencies move by about 1/kRootRatio). The model is symmetric under
// x → −x, so the wing's bending (w, b) and twist (a) decouple.
StickParams massiveRootWing(int n, double tip_mass = 0.0) {
  Build b;
  const double mw = kMbar * kL + tip_mass, jr = kRootRatio * mw * kL * kL;
  const int f1 = b.node("F1", -10, 0), r = b.node("R", 0, 0), f2 = b.node("F2", 10, 0);
  b.element("FE1", f1, r, 1e10, kMbar, 1e10, kIp);
  b.element("FE2", r, f2, 1e10, kMbar, 1e10, kIp);
  b.mass("root", r, kRootRatio * mw, 0, 0, jr, jr);
  int prev = r;
  for (int k = 1; k <= n; ++k) {
    const int w = b.node("W" + std::to_string(k), 0, kL * k / n);
    b.element("WE" + std::to_string(k), prev, w, kEI, kMbar, kGJ, kIp);
    prev = w;
  }
  if (tip_mass > 0) b.mass("tip", prev, tip_mass);
  return b.p;
}

// Wing bending: the energy in w and b of the wing's nodes (R and the fuselage excluded).
std::vector<double> wingBending(const StickModel& s, const ModeShapes& sh) {
  return modesOfKind(s, sh, [&](int k, Dof d) { return s.params().nodes[k].name[0] == 'W' && d != Dof::A; });
}

// Wing twist: the energy in a (t = −a) of the wing's nodes.
std::vector<double> wingTwist(const StickModel& s, const ModeShapes& sh) {
  return modesOfKind(s, sh, [&](int k, Dof d) { return s.params().nodes[k].name[0] == 'W' && d == Dof::A; });
}

// The same wing's Hermite bending model clamped at the root (w = s = 0 there), assembled
// here apart from the builder: separates the discretization error from the root's.
Eigen::VectorXd clampedHermite(int n, double tip_mass = 0.0) {
  const double h = kL / n;
  Eigen::Matrix4d k, m;
  k << 12, 6 * h, -12, 6 * h, 6 * h, 4 * h * h, -6 * h, 2 * h * h, -12, -6 * h, 12, -6 * h, 6 * h, 2 * h * h, -6 * h,
      4 * h * h;
  k *= kEI / (h * h * h);
  m << 156, 22 * h, 54, -13 * h, 22 * h, 4 * h * h, 13 * h, -3 * h * h, 54, 13 * h, 156, -22 * h, -13 * h, -3 * h * h,
      -22 * h, 4 * h * h;
  m *= kMbar * h / 420.0;
  const int nd = 2 * (n + 1);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nd, nd), M = K;
  for (int e = 0; e < n; ++e) {
    K.block<4, 4>(2 * e, 2 * e) += k;
    M.block<4, 4>(2 * e, 2 * e) += m;
  }
  M(2 * n, 2 * n) += tip_mass;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K.bottomRightCorner(nd - 2, nd - 2),
                                                                 M.bottomRightCorner(nd - 2, nd - 2));
  return es.eigenvalues().cwiseSqrt();
}

// Euler–Bernoulli cantilever with tip mass ratio μ = M_t/(m̄L):
//   1 + cos x·cosh x + μ·x·(cos x·sinh x − sin x·cosh x) = 0, x = βL,
// divided by cosh x; the first `count` roots, bracketed on a grid and polished by Newton.
std::vector<double> tipMassBetaL(double mu, int count) {
  const auto g = [mu](double x) {
    return 1.0 / std::cosh(x) + std::cos(x) + mu * x * (std::cos(x) * std::tanh(x) - std::sin(x));
  };
  const auto dg = [mu](double x) {
    const double c = std::cos(x), s = std::sin(x), t = std::tanh(x), sech2 = 1.0 - t * t;
    return -std::tanh(x) / std::cosh(x) - s + mu * (c * t - s) + mu * x * (-s * t + c * sech2 - c);
  };
  std::vector<double> roots;
  for (double x0 = 1e-3, step = 1e-3; roots.size() < static_cast<size_t>(count); x0 += step) {
    if (g(x0) * g(x0 + step) > 0) continue;
    double x = x0 + 0.5 * step;
    for (int it = 0; it < 30; ++it) x -= g(x) / dg(x);
    roots.push_back(x);
  }
  return roots;
}

double cantileverOmega(double betaL) { return betaL * betaL * std::sqrt(kEI / (kMbar * std::pow(kL, 4))); }

}  // namespace

TEST(Stick, CantileverWingMatchesClampedBeamFrequencies) {
  // Clamped-free Euler–Bernoulli: cos βL·cosh βL = −1.
  const double beta[3] = {1.87510407, 4.69409113, 7.85475744};
  const int n = 20;
  const StickModel s(massiveRootWing(n));
  const ModeShapes sh = solveModes(s);
  ASSERT_EQ(sh.kind[2], ModeKind::Roll);
  const std::vector<double> w = wingBending(s, sh);
  const Eigen::VectorXd wc = clampedHermite(n);
  ASSERT_GE(w.size(), 3u);
  for (int j = 0; j < 3; ++j) {
    const double exact = cantileverOmega(beta[j]);
    const double disc = rel(wc(j), exact), root = rel(w[j], wc(j)), total = rel(w[j], exact);
    std::printf("bending %d: omega %.9g, exact %.9g; discretization %.2e, finite root %.2e, total %.2e\n", j + 1,
                w[j], exact, disc, root, total);
    // The finite root (mass ratio 1e-6) moves the frequencies by about that ratio; the
    // Hermite cubics' error with 20 elements is below 3e-5 for the first three.
    EXPECT_LT(root, 2e-6);
    EXPECT_LT(disc, 3e-5);
    EXPECT_LT(total, 1e-4);
    EXPECT_GT(w[j], exact * (1 - 2e-6)) << "consistent mass bounds from above (up to the root's share)";
  }
  // The torsion modes do not interleave with the first three bending modes.
  const std::vector<double> t = wingTwist(s, sh);
  ASSERT_FALSE(t.empty());
  EXPECT_GT(t[0], 2 * w[2]);
  EXPECT_LT(rel(t[0], M_PI / (2 * kL) * std::sqrt(kGJ / kIp)), 1e-3);  // clamped-free torsion, linear elements
}

TEST(Stick, CantileverWithTipMassMatchesTranscendentalEquation) {
  // Self-check of the root finder: μ = 0 is the clamped-free beam.
  const std::vector<double> b0 = tipMassBetaL(0.0, 3);
  EXPECT_NEAR(b0[0], 1.87510407, 1e-8);
  EXPECT_NEAR(b0[1], 4.69409113, 1e-8);
  EXPECT_NEAR(b0[2], 7.85475744, 1e-8);
  const int n = 40;
  for (double mu : {0.2, 1.0, 5.0}) {
    const double mt = mu * kMbar * kL;
    const StickModel s(massiveRootWing(n, mt));
    const ModeShapes sh = solveModes(s);
    const std::vector<double> w = wingBending(s, sh);
    const std::vector<double> beta = tipMassBetaL(mu, 3);
    ASSERT_GE(w.size(), 3u);
    for (int j = 0; j < 3; ++j) {
      const double exact = cantileverOmega(beta[j]);
      std::printf("tip mass ratio %.1f, mode %d: betaL %.9f, omega %.9g, exact %.9g, rel. error %.2e\n", mu, j + 1,
                  beta[j], w[j], exact, rel(w[j], exact));
      EXPECT_LT(rel(w[j], exact), 1e-5);
    }
  }
  // A very light beam (μ = 100): Rayleigh with the static shape, effective beam mass
  // 33/140·m̄L, an upper bound whose error is O(1/μ²).
  const double mu = 100, mt = mu * kMbar * kL;
  const StickModel s(massiveRootWing(n, mt));
  const std::vector<double> w = wingBending(s, solveModes(s));
  const double rayleigh = std::sqrt(3 * kEI / ((mt + 33.0 / 140.0 * kMbar * kL) * std::pow(kL, 3)));
  const double exact = cantileverOmega(tipMassBetaL(mu, 1)[0]);
  std::printf("light beam: omega %.9g, exact %.9g (rel. %.2e), Rayleigh %.9g (rel. %.2e)\n", w[0], exact,
              rel(w[0], exact), rayleigh, rel(w[0], rayleigh));
  // Rayleigh is within 1e-7 of the exact root here; the model's ω_1 (ω_1² about 1e-11 of
  // the model's largest eigenvalue) carries ~1e-6 of the eigensolver's round-off.
  EXPECT_LT(rel(rayleigh, exact), 1e-7);
  EXPECT_LT(exact, rayleigh) << "Rayleigh's quotient bounds from above";
  EXPECT_LT(rel(w[0], exact), 1e-5);
  EXPECT_LT(rel(w[0], rayleigh), 1e-5);
}

namespace {

// A free-free uniform shaft along +y (x = 0): twist t = −a, bending on (w, b).
constexpr double kShaftGJ = 1e7, kShaftIp = 0.1;

StickParams shaft(int n) {
  Build b;
  int prev = b.node("S0", 0, 0);
  for (int k = 1; k <= n; ++k) {
    const int cur = b.node("S" + std::to_string(k), 0, kL * k / n);
    b.element("E" + std::to_string(k), prev, cur, kEI, kMbar, kShaftGJ, kShaftIp);
    prev = cur;
  }
  return b.p;
}

}  // namespace

TEST(Stick, FreeFreeTorsionConvergesAtSecondOrderToShaftFrequencies) {
  // Free-free torsion ω_n = nπ/L·sqrt(GJ/I_p); its rigid rotation is the constructed
  // pitch mode (a = 1 on a shaft along y). Linear elements with consistent inertia give
  // exactly ω_h² = (6c²/h²)(1 − cos θ)/(2 + cos θ), θ = nπ/N, c² = GJ/I_p: error θ²/24.
  const double c = std::sqrt(kShaftGJ / kShaftIp);
  const int kModes = 3;
  std::vector<std::vector<double>> err;
  const std::vector<int> counts{10, 20, 40, 80};
  for (int n : counts) {
    const StickModel s(shaft(n));
    const ModeShapes sh = solveModes(s);
    const std::vector<double> t = modesOfKind(s, sh, [](int, Dof d) { return d == Dof::A; });
    ASSERT_GE(t.size(), static_cast<size_t>(kModes));
    std::vector<double> e;
    for (int j = 1; j <= kModes; ++j) {
      const double exact = j * M_PI / kL * c, h = kL / n, th = j * M_PI / n;
      const double discrete = c * std::sqrt(6 / (h * h) * (1 - std::cos(th)) / (2 + std::cos(th)));
      EXPECT_LT(rel(t[j - 1], discrete), 1e-10) << n << " elements, mode " << j;
      e.push_back((t[j - 1] - exact) / exact);
      EXPECT_GT(e.back(), 0.0) << "consistent inertia bounds from above";
    }
    err.push_back(e);
  }
  for (int j = 0; j < kModes; ++j) {
    for (size_t i = 1; i < counts.size(); ++i) {
      const double rate = std::log2(err[i - 1][j] / err[i][j]);
      if (i + 1 == counts.size())
        std::printf("torsion mode %d: rel. error %.3e (80 el.), rate %.4f\n", j + 1, err[i][j], rate);
      EXPECT_NEAR(rate, 2.0, 0.1) << "mode " << j + 1 << ", " << counts[i] << " elements";
    }
    const double th = (j + 1) * M_PI / counts.back();
    EXPECT_NEAR(err.back()[j], th * th / 24, 0.01 * th * th / 24);  // the leading term
  }
  EXPECT_LT(err.back()[0], 7e-5);
}

TEST(Stick, FixedFreeTorsionOnMassiveRootMatchesQuarterWaveFrequencies) {
  // The wing's twist on the massive root: ω_n = (2n−1)π/(2L)·sqrt(GJ/I_p); second order.
  const double c = std::sqrt(kGJ / kIp);
  std::vector<double> e;
  for (int n : {20, 40}) {
    const StickModel s(massiveRootWing(n));
    const ModeShapes sh = solveModes(s);
    const std::vector<double> t = wingTwist(s, sh);
    ASSERT_GE(t.size(), 2u);
    e.push_back(rel(t[0], M_PI / (2 * kL) * c));
    EXPECT_LT(rel(t[1], 3 * M_PI / (2 * kL) * c), 4e-3);
  }
  std::printf("fixed-free torsion: rel. error %.3e (40 el.), rate %.4f\n", e[1], std::log2(e[0] / e[1]));
  EXPECT_NEAR(std::log2(e[0] / e[1]), 2.0, 0.1);
  const double th = M_PI / 80;  // θ = kh of the first mode, 40 elements
  EXPECT_NEAR(e[1], th * th / 24, 0.01 * th * th / 24);
}

namespace {

// Rigid field w = c + fx·x + fy·y (a = fx, b = fy) and its exact inner product over the
// structure, by hand: ∫ m̄ w_f w_g along each element (w linear there), ∫ I_p t_f t_g with
// the constant twist t = −e_y·fx + e_x·fy, and the lumped masses at their arm positions
// m·w_f(x + d_x, y + d_y)·w_g(…) plus J_y·fx·gx + J_x·fy·gy.
struct Field {
  double c = 0, fx = 0, fy = 0;
  double at(double x, double y) const { return c + fx * x + fy * y; }
};

double rigidInner(const StickParams& p, const Field& f, const Field& g) {
  double sum = 0;
  for (const StickElement& el : p.elements) {
    const StickNode &na = p.nodes[el.a], &nb = p.nodes[el.b];
    const double L = std::hypot(nb.x - na.x, nb.y - na.y), ex = (nb.x - na.x) / L, ey = (nb.y - na.y) / L;
    const double fa = f.at(na.x, na.y), fb = f.at(nb.x, nb.y), ga = g.at(na.x, na.y), gb = g.at(nb.x, nb.y);
    sum += el.mass_per_length * L * (2 * fa * ga + fa * gb + fb * ga + 2 * fb * gb) / 6;
    sum += el.polar_inertia * L * (-ey * f.fx + ex * f.fy) * (-ey * g.fx + ex * g.fy);
  }
  for (const LumpedMass& m : p.masses) {
    const StickNode& nd = p.nodes[m.node];
    sum += m.mass * f.at(nd.x + m.dx, nd.y + m.dy) * g.at(nd.x + m.dx, nd.y + m.dy);
    sum += m.jy * f.fx * g.fx + m.jx * f.fy * g.fy;
  }
  return sum;
}

// A fuselage F1–F5 along x (symmetric fore and aft about x = 80), a right wing of three
// elements and a shorter left wing of two from F3, lumped masses on arms: not symmetric
// about any y, but with no pitch–roll product of inertia (everything off the fuselage
// sits at x = 80, and the fuselage is symmetric about it).
StickParams asymmetricAircraft() {
  Build b;
  int f[5];
  for (int k = 0; k < 5; ++k) f[k] = b.node("F" + std::to_string(k + 1), 40.0 * k, 0);
  b.element("FE1", f[0], f[1], 1e9, 0.05, 8e8, 2.0);
  b.element("FE2", f[1], f[2], 2e9, 0.08, 1.5e9, 3.0);
  b.element("FE3", f[2], f[3], 2e9, 0.08, 1.5e9, 3.0);
  b.element("FE4", f[3], f[4], 1e9, 0.05, 8e8, 2.0);
  const int r1 = b.node("W1R", 80, 30), r2 = b.node("W2R", 80, 60), r3 = b.node("W3R", 80, 100);
  const int l1 = b.node("W1L", 80, -30), l2 = b.node("W2L", 80, -60);
  b.element("WR1", f[2], r1, 6e8, 0.05, 5e8, 0.6);
  b.element("WR2", r1, r2, 4e8, 0.04, 3e8, 0.4);
  b.element("WR3", r2, r3, 2e8, 0.03, 1.5e8, 0.2);
  b.element("WL1", f[2], l1, 6e8, 0.05, 5e8, 0.6);
  b.element("WL2", l1, l2, 4e8, 0.04, 3e8, 0.4);
  b.mass("nose", f[0], 5, 0, 0, 0, 0);
  b.mass("fwd", f[1], 20, 0, 0, 100, 50);
  b.mass("centre", f[2], 40, 0, 0, 300, 200);
  b.mass("aft", f[3], 20, 0, 0, 100, 50);
  b.mass("tail", f[4], 5, 0, 0, 0, 0);
  b.mass("store_r", r2, 8, 0, 5, 10, 3);
  b.mass("tip_r", r3, 2);
  b.mass("store_l", l2, 6, 0, -3, 4, 2);
  return b.p;
}

// Rigid-mode properties shared by the non-symmetric cases: kinds, M-orthogonality among
// the rigid modes and to the flexible ones, no stress in the rigid modes.
void expectRigidModesClean(const StickModel& s, const ModeShapes& sh) {
  EXPECT_EQ(sh.kind[0], ModeKind::Bounce);
  EXPECT_EQ(sh.kind[1], ModeKind::Pitch);
  EXPECT_EQ(sh.kind[2], ModeKind::Roll);
  for (int j = 3; j < s.dofs(); ++j) EXPECT_EQ(sh.kind[j], ModeKind::Flexible);
  const ModalModel m = buildModalModel(s, sh, ModelRequest{});
  EXPECT_EQ(m.rigid, (std::vector<int>{0, 1, 2}));
  const Eigen::MatrixXd g = sh.phi.transpose() * s.M() * sh.phi;
  double worst = 0;
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < s.dofs(); ++j) {
      if (j != r) worst = std::max(worst, std::abs(g(r, j)) / std::sqrt(g(r, r) * g(j, j)));
    }
  }
  EXPECT_LT(worst, 1e-10) << "rigid modes M-orthogonal to each other and to the flexible ones";
  const double knorm = norm2(s.K());
  for (int r = 0; r < 3; ++r) {
    const Eigen::VectorXd phi = sh.phi.col(r);
    EXPECT_LE((s.K() * phi).norm(), 1e-12 * knorm * phi.norm()) << modeKindName(sh.kind[r]) << " is stress free";
    EXPECT_EQ(sh.omega(r), 0.0);
  }
}

}  // namespace

TEST(Stick, RollGeneralizedMassIsRollInertiaAboutCentreOfMass) {
  const StickParams p = asymmetricAircraft();
  const StickModel s(p);
  ASSERT_TRUE(s.hasB());
  const ModeShapes sh = solveModes(s);
  const double mass = rigidInner(p, {1, 0, 0}, {1, 0, 0});
  const double xcg = rigidInner(p, {1, 0, 0}, {0, 1, 0}) / mass, ycg = rigidInner(p, {1, 0, 0}, {0, 0, 1}) / mass;
  const Field pitch{-xcg, 1, 0}, roll{-ycg, 0, 1};
  const double iyy = rigidInner(p, pitch, pitch), ixx = rigidInner(p, roll, roll), ixy = rigidInner(p, pitch, roll);
  std::printf("mass %.12g, cg (%.12g, %.12g), Iyy %.12g, Ixx %.12g, Ixy %.3g\n", mass, xcg, ycg, iyy, ixx, ixy);
  ASSERT_LT(std::abs(ixy), 1e-12 * std::sqrt(ixx * iyy)) << "the model is built without a pitch–roll product";
  ASSERT_GT(std::abs(ycg), 1.0) << "and not symmetric about y = 0";
  EXPECT_NEAR(s.totalMass(), mass, 1e-13 * mass);
  EXPECT_NEAR(s.xcg(), xcg, 1e-12 * 160);
  EXPECT_NEAR(s.ycg(), ycg, 1e-12 * 160);
  EXPECT_LT(rel(sh.gen_mass(0), mass), 1e-12);
  EXPECT_LT(rel(sh.gen_mass(1), iyy), 1e-12);
  EXPECT_LT(rel(sh.gen_mass(2), ixx), 1e-12);
  expectRigidModesClean(s, sh);
}

TEST(Stick, RollModeLosesItsPitchProductByGramSchmidt) {
  // Masses on fore-aft arms off the centreline give a pitch–roll product I_xy: roll made
  // M-orthogonal to pitch keeps I_xx − I_xy²/I_yy.
  StickParams p = asymmetricAircraft();
  p.masses.push_back({"pod", 7, 10, 25, 4, 30, 5});  // on W3R, 25 aft and 4 outboard
  p.masses.push_back({"probe", 0, 3, -20, 0, 0, 0});
  const StickModel s(p);
  const ModeShapes sh = solveModes(s);
  const double mass = rigidInner(p, {1, 0, 0}, {1, 0, 0});
  const double xcg = rigidInner(p, {1, 0, 0}, {0, 1, 0}) / mass, ycg = rigidInner(p, {1, 0, 0}, {0, 0, 1}) / mass;
  const Field pitch{-xcg, 1, 0}, roll{-ycg, 0, 1};
  const double iyy = rigidInner(p, pitch, pitch), ixx = rigidInner(p, roll, roll), ixy = rigidInner(p, pitch, roll);
  std::printf("Iyy %.12g, Ixx %.12g, Ixy %.12g\n", iyy, ixx, ixy);
  ASSERT_GT(std::abs(ixy), 1e-3 * std::sqrt(ixx * iyy));
  EXPECT_LT(rel(sh.gen_mass(0), mass), 1e-12);
  EXPECT_LT(rel(sh.gen_mass(1), iyy), 1e-12);
  EXPECT_LT(rel(sh.gen_mass(2), ixx - ixy * ixy / iyy), 1e-12);
  // The roll mode is the roll field less (I_xy/I_yy) of the pitch field.
  Eigen::VectorXd want = Eigen::VectorXd::Zero(s.dofs());
  for (int k = 0; k < s.nodes(); ++k) {
    const StickNode& nd = p.nodes[k];
    want(s.dof(k, Dof::W)) = roll.at(nd.x, nd.y) - ixy / iyy * pitch.at(nd.x, nd.y);
    want(s.dof(k, Dof::A)) = -ixy / iyy;
    want(s.dof(k, Dof::B)) = 1.0;
  }
  EXPECT_LT((sh.phi.col(2) - want).lpNorm<Eigen::Infinity>(), 1e-12 * want.lpNorm<Eigen::Infinity>());
  expectRigidModesClean(s, sh);
}

namespace {

// A symmetric aircraft (fuselage F1–F5, wings with a swept outboard element, masses on
// arms with rotary inertias) as the full model (mirrored wing) or the half-model
// (centreline items halved).
StickParams symmetricAircraft(bool half) {
  Build b;
  const double h = half ? 0.5 : 1.0;  // centreline items
  int f[5];
  for (int k = 0; k < 5; ++k) f[k] = b.node("F" + std::to_string(k + 1), 40.0 * k, 0);
  // EI, m̄, GJ, I_p of the whole fuselage's elements.
  const double fe[4][4] = {
      {1e9, 0.05, 8e8, 2.0}, {2e9, 0.09, 1.5e9, 3.0}, {1.8e9, 0.07, 1.2e9, 2.5}, {7e8, 0.04, 6e8, 1.5}};
  for (int e = 0; e < 4; ++e)
    b.element("FE" + std::to_string(e + 1), f[e], f[e + 1], h * fe[e][0], h * fe[e][1], h * fe[e][2], h * fe[e][3]);
  b.mass("nose", f[0], h * 5, 0, 0, h * 2, h * 1);
  b.mass("crew", f[1], h * 15, 10, 0, h * 40, h * 20);
  b.mass("engine", f[3], h * 30, -5, 0, h * 200, h * 90);
  b.mass("tail", f[4], h * 4, 8, 0, h * 6, h * 12);
  for (int side : half ? std::vector<int>{1} : std::vector<int>{1, -1}) {
    const std::string sfx = side > 0 ? "R" : "L";
    const int w1 = b.node("W1" + sfx, 80, side * 30), w2 = b.node("W2" + sfx, 80, side * 60),
              w3 = b.node("W3" + sfx, 92, side * 100);
    b.element("WE1" + sfx, f[2], w1, 6e8, 0.05, 5e8, 0.6);
    b.element("WE2" + sfx, w1, w2, 4e8, 0.04, 3e8, 0.4);
    b.element("WE3" + sfx, w2, w3, 2e8, 0.03, 1.5e8, 0.2);
    b.mass("store" + sfx, w2, 8, -12, side * 4, 10, 3);
    b.mass("tip" + sfx, w3, 2, 5, 0, 1, 0.5);
  }
  b.p.symmetric = half;
  return b.p;
}

}  // namespace

TEST(Stick, HalfModelHasTheFullModelsSymmetricModes) {
  const StickModel full(symmetricAircraft(false)), half(symmetricAircraft(true));
  const ModeShapes sf = solveModes(full), sh = solveModes(half);
  ASSERT_EQ(sh.kind[1], ModeKind::Pitch);
  ASSERT_EQ(sh.kind[2], ModeKind::Flexible);
  EXPECT_NEAR(full.ycg(), 0.0, 1e-12 * full.size());
  // Mirror y → −y: w and a keep their values at the mirror node, b changes sign.
  const auto mirror = [&](const Eigen::VectorXd& v) {
    Eigen::VectorXd m(v.size());
    for (int k = 0; k < full.nodes(); ++k) {
      const int k2 = full.nodeAt(full.params().nodes[k].x, -full.params().nodes[k].y);
      m(full.dof(k2, Dof::W)) = v(full.dof(k, Dof::W));
      m(full.dof(k2, Dof::A)) = v(full.dof(k, Dof::A));
      m(full.dof(k2, Dof::B)) = -v(full.dof(k, Dof::B));
    }
    return m;
  };
  std::vector<int> sym;
  for (int j = 3; j < full.dofs(); ++j) {
    const Eigen::VectorXd v = sf.phi.col(j), mv = mirror(v);
    const double scale = v.lpNorm<Eigen::Infinity>();
    const bool s = (mv - v).lpNorm<Eigen::Infinity>() < 1e-7 * scale;
    const bool a = (mv + v).lpNorm<Eigen::Infinity>() < 1e-7 * scale;
    EXPECT_TRUE(s || a) << "full mode " << j << " neither symmetric nor antisymmetric";
    if (s) sym.push_back(j);
  }
  ASSERT_EQ(static_cast<int>(sym.size()), half.dofs() - 2);
  double worst = 0, worst_shape = 0;
  for (int i = 0; i < static_cast<int>(sym.size()); ++i) {
    const int jh = 2 + i, jf = sym[i];
    worst = std::max(worst, rel(sh.omega(jh), sf.omega(jf)));
    // The half-model's shape (unit generalized mass of the whole aircraft) is the full
    // model's on the nodes at y ≥ 0.
    for (int k = 0; k < half.nodes(); ++k) {
      const int kf = full.nodeNamed(half.params().nodes[k].name);
      for (Dof d : {Dof::W, Dof::A, Dof::B}) {
        if (half.dof(k, d) < 0) continue;
        worst_shape = std::max(worst_shape, std::abs(sh.phi(half.dof(k, d), jh) - sf.phi(full.dof(kf, d), jf)) /
                                                sf.phi.col(jf).lpNorm<Eigen::Infinity>());
      }
    }
  }
  std::printf("half vs full: %zu symmetric modes, worst rel. frequency %.2e, worst shape %.2e\n", sym.size(), worst,
              worst_shape);
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_shape, 1e-7);
  // Rigid generalized masses of the whole aircraft.
  EXPECT_LT(rel(sh.gen_mass(0), sf.gen_mass(0)), 1e-12);
  EXPECT_LT(rel(sh.gen_mass(1), sf.gen_mass(1)), 1e-12);
  EXPECT_LT(rel(2 * half.totalMass(), full.totalMass()), 1e-12);
  EXPECT_NEAR(half.xcg(), full.xcg(), 1e-12 * full.size());
}

namespace {

// The ConfigError that building `p` throws (fails the test if none).
ConfigError refusal(const StickParams& p) {
  try {
    const StickModel s(p);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "structure accepted";
  return ConfigError("", "", "");
}

// A fuselage F1–F3 along x with a two-element wing from F2.
Build fuselageAndWing(double wing_gj, double wing_ip) {
  Build b;
  const int f1 = b.node("F1", 0, 0), f2 = b.node("F2", 50, 0), f3 = b.node("F3", 100, 0);
  const int w1 = b.node("W1", 50, 40), w2 = b.node("W2", 50, 80);
  b.element("FE1", f1, f2, 1e9, 0.05, 8e8, 2.0);
  b.element("FE2", f2, f3, 1e9, 0.05, 8e8, 2.0);
  b.element("WE1", f2, w1, 4e8, 0.04, wing_gj, wing_ip);
  b.element("WE2", w1, w2, 4e8, 0.04, wing_gj, wing_ip);
  return b;
}

}  // namespace

TEST(Stick, DofWithoutMassIsRefusedNamingNodeAndDof) {
  // A wing with torsion stiffness but no polar inertia: its twist DOFs (a) carry no mass.
  const ConfigError e = refusal(fuselageAndWing(3e8, 0.0).p);
  EXPECT_EQ(e.key(), "structure");
  EXPECT_NE(e.detail().find("DOF a of node W1 carries no mass"), std::string::npos) << e.what();
  // A fuselage alone with torsion but no I_p; one node's roll inertia brings in b.
  Build b;
  for (int k = 0; k < 3; ++k) b.node("F" + std::to_string(k + 1), 50.0 * k, 0);
  b.element("FE1", 0, 1, 1e9, 0.05, 8e8, 0.0);
  b.element("FE2", 1, 2, 1e9, 0.05, 8e8, 0.0);
  b.mass("engine", 1, 10, 0, 0, 0, 40);
  const ConfigError e2 = refusal(b.p);
  EXPECT_NE(e2.detail().find("DOF b of node F1 carries no mass"), std::string::npos) << e2.what();
}

TEST(Stick, WingWithoutTorsionStiffnessIsAMechanism) {
  // No GJ anywhere on the wing: its twist is held by nothing.
  const ConfigError e = refusal(fuselageAndWing(0.0, 0.5).p);
  EXPECT_EQ(e.key(), "structure");
  EXPECT_NE(e.detail().find("DOF a of node W1 has no stiffness"), std::string::npos) << e.what();
  // GJ only on the outer element: every DOF has stiffness, but W1 and W2 twist together
  // freely (a mechanism only the factorization sees).
  Build b = fuselageAndWing(3e8, 0.5);
  b.p.elements[2].gj = 0.0;
  const ConfigError e2 = refusal(b.p);
  EXPECT_NE(e2.detail().find("singular at DOF a of node W"), std::string::npos) << e2.what();
  EXPECT_NE(e2.detail().find("beyond the rigid-body modes"), std::string::npos) << e2.what();
  // With GJ on both, the same structure is accepted.
  EXPECT_NO_THROW(StickModel(fuselageAndWing(3e8, 0.5).p));
}

TEST(Stick, DisconnectedDuplicateAndZeroLengthStructuresAreRefused) {
  {
    Build b;  // two separate beams
    const int f1 = b.node("F1", 0, 0), f2 = b.node("F2", 50, 0), g1 = b.node("G1", 100, 0), g2 = b.node("G2", 150, 0);
    b.element("FE1", f1, f2, 1e9, 0.05);
    b.element("GE1", g1, g2, 1e9, 0.05);
    const ConfigError e = refusal(b.p);
    EXPECT_EQ(e.key(), "structure.nodes.G1");
    EXPECT_NE(e.detail().find("not connected to node F1"), std::string::npos) << e.what();
  }
  {
    Build b;  // two nodes at one position
    const int f1 = b.node("F1", 0, 0), f2 = b.node("F2", 50, 0), f3 = b.node("F3", 50, 0);
    b.element("FE1", f1, f2, 1e9, 0.05);
    b.element("FE2", f1, f3, 1e9, 0.05);
    const ConfigError e = refusal(b.p);
    EXPECT_EQ(e.key(), "structure.nodes.F3");
    EXPECT_NE(e.detail().find("same position as node F2"), std::string::npos) << e.what();
  }
  {
    Build b;  // an element between nodes 1e-10 apart in a model 100 long
    const int f1 = b.node("F1", 0, 0), f2 = b.node("F2", 100, 0), f3 = b.node("F3", 100, 1e-10);
    b.element("FE1", f1, f2, 1e9, 0.05);
    b.element("FE2", f2, f3, 1e9, 0.05, 1e8, 1.0);
    const ConfigError e = refusal(b.p);
    EXPECT_EQ(e.key(), "structure.elements.FE2");
    EXPECT_NE(e.detail().find("zero length"), std::string::npos) << e.what();
  }
  {
    Build b;  // an element from a node to itself
    const int f1 = b.node("F1", 0, 0), f2 = b.node("F2", 100, 0);
    b.element("FE1", f1, f2, 1e9, 0.05);
    b.element("FE2", f2, f2, 1e9, 0.05);
    const ConfigError e = refusal(b.p);
    EXPECT_EQ(e.key(), "structure.elements.FE2");
    EXPECT_NE(e.detail().find("both ends at node F2"), std::string::npos) << e.what();
  }
  {
    Build b = fuselageAndWing(3e8, 0.5);  // a half-model with a node at y < 0
    b.p.nodes[4].y = -80;
    b.p.symmetric = true;
    const ConfigError e = refusal(b.p);
    EXPECT_EQ(e.key(), "structure.nodes.W2");
    EXPECT_NE(e.detail().find("expected y >= 0"), std::string::npos) << e.what();
  }
}

namespace {

// fighter-model.md, the symmetric half-model: every centreline item halved (fuselage
// elements' EI, GJ, w̄, I_p; lumped masses on F1–F20 with their inertias), one wing.
StickParams fighterHalf() {
  const double g = 386.088;
  Build b;
  const double fx[20] = {0,   40,  80,  125, 170, 215, 260, 300, 340, 378,
                         412, 446, 486, 526, 566, 606, 646, 690, 730, 756};
  for (int k = 0; k < 20; ++k) b.node("F" + std::to_string(k + 1), fx[k], 0);
  const double wy[7] = {50, 80, 107.5, 140, 170, 200, 230.5};
  for (int k = 0; k < 7; ++k) b.node("W" + std::to_string(k + 1), 446, wy[k]);
  const auto node = [&](const std::string& n) {
    for (size_t i = 0; i < b.p.nodes.size(); ++i) {
      if (b.p.nodes[i].name == n) return static_cast<int>(i);
    }
    throw std::runtime_error("no node " + n);
  };
  struct El {
    const char *name, *a, *b;
    double ei, wbar, gj, ip;
  };
  const El els[] = {
      {"FE1", "F1", "F2", 5.7e+09, 3, 4.6e+09, 1.52297},    {"FE2", "F2", "F3", 1.1e+10, 3, 9.1e+09, 1.98918},
      {"FE3", "F3", "F4", 2.3e+10, 4, 1.8e+10, 3.35675},    {"FE4", "F4", "F5", 3.8e+10, 5, 3e+10, 5.18017},
      {"FE5", "F5", "F6", 4.6e+10, 8, 3.4e+10, 10.0288},    {"FE6", "F6", "F7", 4.9e+10, 10, 3.8e+10, 14.9189},
      {"FE7", "F7", "F8", 6.8e+10, 12, 4.9e+10, 24.3675},   {"FE8", "F8", "F9", 9.1e+10, 18, 6.1e+10, 41.9593},
      {"FE9", "F9", "F10", 1.06e+11, 24, 6.8e+10, 63.6539}, {"FE10", "F10", "F11", 1.14e+11, 28, 7.6e+10, 74.2629},
      {"FE11", "F11", "F12", 1.22e+11, 30, 8.4e+10, 79.5674}, {"FE12", "F12", "F13", 1.14e+11, 28, 7.6e+10, 65.2701},
      {"FE13", "F13", "F14", 9.9e+10, 24, 6.5e+10, 48.735}, {"FE14", "F14", "F15", 8.4e+10, 20, 5.7e+10, 35.0179},
      {"FE15", "F15", "F16", 6.8e+10, 14, 4.6e+10, 20.8864}, {"FE16", "F16", "F17", 4.9e+10, 8, 3.4e+10, 10.0288},
      {"FE17", "F17", "F18", 3e+10, 6, 2.3e+10, 6.2162},    {"FE18", "F18", "F19", 1.9e+10, 4, 1.5e+10, 3.35675},
      {"FE19", "F19", "F20", 1.1e+10, 3, 9.5e+09, 1.98918}, {"WE1", "F12", "W1", 2.3e+10, 4, 5.4e+10, 35.9378},
      {"WE2", "W1", "W2", 1.14e+10, 20, 2.25e+10, 135.428}, {"WE3", "W2", "W3", 9.1e+09, 17, 1.8e+10, 91.3528},
      {"WE4", "W3", "W4", 6.1e+09, 14, 1.26e+10, 57.2222},  {"WE5", "W4", "W5", 3.4e+09, 11, 7.2e+09, 32.2759},
      {"WE6", "W5", "W6", 1.9e+09, 8, 4.05e+09, 16.0524},   {"WE7", "W6", "W7", 9.5e+08, 5.5, 1.98e+09, 6.87018},
  };
  for (const El& e : els) {
    const double h = e.name[0] == 'F' ? 0.5 : 1.0;
    b.element(e.name, node(e.a), node(e.b), h * e.ei, h * e.wbar / g, h * e.gj, h * e.ip);
  }
  struct Lm {
    const char *name, *node;
    double w, dx, jy, jx;
  };
  const Lm lms[] = {
      {"radar", "F3", 500, 0, 0, 0},           {"gun", "F4", 600, 0, 0, 0},
      {"crew_front", "F4", 550, 25, 0, 0},     {"crew_rear", "F6", 550, 0, 0, 0},
      {"ammo_drum", "F6", 600, 15, 0, 0},      {"avionics_aft", "F7", 400, 0, 0, 0},
      {"fuel_cell_1", "F8", 1500, 0, 0, 0},    {"systems", "F8", 1000, 0, 0, 0},
      {"fuel_cell_2", "F9", 900, 0, 0, 0},     {"fuel_cell_3", "F10", 900, 0, 0, 0},
      {"fuel_cell_4", "F11", 900, 0, 0, 0},    {"cl_store", "F11", 1800, 18, 5000, 150},
      {"fuel_cell_5", "F12", 800, 0, 0, 0},    {"engine_1", "F12", 1500, 0, 0, 2331.07},
      {"engine_2", "F13", 2600, 0, 0, 4040.53}, {"engine_3", "F14", 2200, 0, 0, 3418.91},
      {"engine_4", "F15", 1400, 0, 0, 2175.67}, {"stabilator", "F18", 650, 10, 0, 4545.6},
      {"fin", "F19", 300, 0, 0, 932.43},       {"wing_fuel_1", "W1", 250, 0, 0, 0},
      {"wing_fuel_2", "W2", 300, 0, 0, 0},     {"wing_fuel_3", "W3", 250, 0, 0, 0},
      {"main_gear_upper", "W3", 300, 0, 0, 0}, {"inbd_pylon_store", "W2", 700, -40, 1510.88, 200},
      {"outbd_pylon_tank", "W4", 900, -30, 5614.01, 400}, {"flaps_fold", "W5", 300, 30, 0, 0},
      {"aileron_spoiler", "W6", 150, 20, 0, 0}, {"tip", "W7", 50, 0, 0, 0},
  };
  for (const Lm& m : lms) {
    const double h = m.node[0] == 'F' ? 0.5 : 1.0;
    b.mass(m.name, node(m.node), h * m.w / g, m.dx, 0, h * m.jy, h * m.jx);
  }
  b.p.symmetric = true;
  b.p.gravity = g;
  return b.p;
}

}  // namespace

TEST(Stick, FighterHalfModelMatchesSpecSanityFigures) {
  const StickModel s(fighterHalf());
  const ModeShapes sh = solveModes(s);
  const auto hz = [&](int j) { return sh.omega(j) / (2 * M_PI); };
  std::printf("fighter: bounce %.7f, pitch %.6g, x_cg %.6f, weight %.2f; f1..f3 %.4f %.4f %.4f Hz\n", sh.gen_mass(0),
              sh.gen_mass(1), s.xcg(), 2 * s.totalMass() * 386.088, hz(2), hz(3), hz(4));
  EXPECT_EQ(s.dofs(), 61);  // w, a at 27 nodes, b at the 7 off the centreline
  EXPECT_EQ(sh.kind[1], ModeKind::Pitch);
  EXPECT_EQ(sh.kind[2], ModeKind::Flexible);
  EXPECT_LT(rel(sh.gen_mass(0), 105.6016), 1e-6);  // the whole aircraft's sprung mass
  EXPECT_LT(rel(sh.gen_mass(1), 1.6428e6), 1e-4);  // pitch inertia about the cg
  EXPECT_LT(rel(s.xcg(), 417.910), 1e-5);
  EXPECT_NEAR(2 * s.totalMass() * 386.088, 40771.5, 0.05);  // the spec's sprung weight
  EXPECT_NEAR(hz(2), 6.377, 0.0005);  // first wing bending
  EXPECT_NEAR(hz(3), 8.353, 0.0005);  // first fuselage bending
  EXPECT_NEAR(hz(4), 15.33, 0.005);   // wing torsion with second fuselage bending
}
