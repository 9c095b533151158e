// Free-free beam modes against analytic Euler–Bernoulli values and the spec's figures.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "taxidyn/structure/beam.hpp"
#include "taxidyn/structure/modal_model.hpp"

using namespace taxidyn::structure;

namespace {

BeamParams reference(int elements = 12) {
  BeamParams p;
  p.elements = elements;
  return p;
}

// The modal model of a beam (all modes), gears at nodes 2 and 9 when it has them.
ModalModel beamModel(const BeamParams& p) {
  const StickModel s(beamStick(p));
  ModelRequest req;
  if (p.elements >= 8) req.gear_nodes = {1, 8};
  return buildModalModel(s, solveModes(s), req);
}

double hz(const ModalModel& m, int j) { return m.omega(j) / (2 * M_PI); }

// Free-free Euler–Bernoulli: cos(βL)·cosh(βL) = 1, solved by Newton from (2n+1)π/2.
double betaL(int n) {
  double x = (2 * n + 1) * M_PI / 2;
  for (int it = 0; it < 50; ++it) {
    const double f = std::cos(x) * std::cosh(x) - 1.0;
    const double df = -std::sin(x) * std::cosh(x) + std::cos(x) * std::sinh(x);
    x -= f / df;
  }
  return x;
}

double analyticOmega(const BeamParams& p, int n) {
  const double mbar = p.weight / (p.gravity * p.length);
  const double bl = betaL(n);
  return bl * bl * std::sqrt(p.ei / (mbar * std::pow(p.length, 4)));
}

}  // namespace

TEST(ModalModel, ReferenceFrequenciesMatchSpec) {
  const ModalModel m = beamModel(reference());
  ASSERT_EQ(m.modes(), 26);
  EXPECT_NEAR(hz(m, 2), 0.3855, 0.0005);    // first flexible
  EXPECT_NEAR(hz(m, 12), 22.84, 0.005);     // eleventh flexible
  EXPECT_NEAR(hz(m, 13), 29.28, 0.005);     // mode 14
  EXPECT_NEAR(hz(m, 25), 148.6, 0.05);      // mode 26
  for (int j = 3; j < 26; ++j) EXPECT_GT(m.omega(j), m.omega(j - 1));
}

TEST(ModalModel, FlexibleFrequenciesConvergeToEulerBernoulliAtFourthOrder) {
  // Hermite cubics with consistent mass: frequency error O(h^4).
  const int kModes = 4;
  std::vector<std::array<double, kModes>> err;
  for (int ne : {6, 12, 24, 48}) {
    const BeamParams p = reference(ne);
    const ModalModel m = beamModel(p);
    std::array<double, kModes> e{};
    for (int n = 1; n <= kModes; ++n) {
      const double exact = analyticOmega(p, n);
      e[n - 1] = (m.omega(1 + n) - exact) / exact;
      EXPECT_GT(e[n - 1], 0.0) << "consistent mass is an upper bound";
    }
    err.push_back(e);
  }
  for (int n = 0; n < kModes; ++n) {
    const double rate = std::log2(err[2][n] / err[3][n]);
    std::printf("flexible mode %d: relative error %.3e (48 el.), rate %.3f\n", n + 1, err[3][n], rate);
    EXPECT_NEAR(rate, 4.0, 0.15);
  }
  EXPECT_LT(err[3][0], 1e-7);
}

TEST(ModalModel, RigidModesCarryTotalMassAndPitchInertia) {
  const BeamParams p = reference();
  const ModalModel m = beamModel(p);
  const double mass = p.weight / p.gravity;
  const double inertia = mass * p.length * p.length / 12.0;  // uniform bar about its centre
  EXPECT_EQ(m.kind[0], ModeKind::Bounce);
  EXPECT_EQ(m.kind[1], ModeKind::Pitch);
  EXPECT_NEAR(m.gen_mass(0), mass, 1e-12 * mass);
  EXPECT_NEAR(m.gen_mass(1), inertia, 1e-12 * inertia);
  EXPECT_EQ(m.omega(0), 0.0);
  EXPECT_EQ(m.omega(1), 0.0);
  EXPECT_EQ(m.zeta(0), 0.0);
  EXPECT_EQ(m.zeta(2), 0.02);
}

TEST(ModalModel, ModesAreMassOrthogonalAndRigidModesStressFree) {
  for (int ne : {12, 100}) {
    const StickModel beam(beamStick(reference(ne)));
    const ModeShapes m = solveModes(beam);
    const auto modes = [&] { return static_cast<int>(m.omega.size()); };
    const Eigen::MatrixXd g = m.phi.transpose() * beam.M() * m.phi;
    double worst = 0;
    for (int i = 0; i < modes(); ++i) {
      for (int j = 0; j < modes(); ++j) {
        const double expect = i == j ? m.gen_mass(i) : 0.0;
        worst = std::max(worst, std::abs(g(i, j) - expect) / std::sqrt(m.gen_mass(i) * m.gen_mass(j)));
      }
    }
    EXPECT_LT(worst, 1e-10) << ne << " elements";
    // K·φ_rigid = 0 relative to the size of K·φ.
    for (int r = 0; r < 2; ++r) {
      const double scale = beam.K().norm() * m.phi.col(r).norm();
      EXPECT_LT((beam.K() * m.phi.col(r)).norm(), 1e-12 * scale);
    }
  }
}

TEST(ModalModel, SignRuleMakesNoseDisplacementPositive) {
  const StickModel beam(beamStick(reference()));
  const ModeShapes m = solveModes(beam);
  for (int j = 2; j < m.phi.cols(); ++j) EXPECT_GT(m.phi(beam.dof(0, Dof::W), j), 0.0) << "mode " << j + 1;
}

TEST(ModalModel, TruncationKeepsTheFirstModes) {
  const ModalModel m = beamModel(reference());
  const ModalModel t = m.truncated(8);
  ASSERT_EQ(t.modes(), 8);
  EXPECT_EQ(t.gear_rows.cols(), 8);
  EXPECT_EQ(t.omega(7), m.omega(7));
  EXPECT_EQ((t.gear_rows - m.gear_rows.leftCols(8)).norm(), 0.0);
  EXPECT_EQ(t.rigid, (std::vector<int>{0, 1}));
}
