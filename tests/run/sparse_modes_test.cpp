// The sparse eigensolver (shift-invert Lanczos on the sparse matrices, issue 16) against
// the dense solver in long double, the oracle, and in double: the lowest modes of the 12- and 120-element beams and
// of stick models (the demo's, the fighter's full model with roll), frequencies to 1e-10
// relative and shapes to 1e-8 of their largest entry (both under the sign rule).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "support/cli_helpers.hpp"
#include "support/config_error.hpp"
#include "taxidyn/config/config.hpp"
#include "taxidyn/structure/modal_model.hpp"
#include "taxidyn/structure/stick.hpp"

using namespace taxidyn;
using structure::EigenSolver;

namespace {

using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

// Largest relative frequency error and shape error (of the shape's largest entry) of the
// lowest `count` modes of `sh` against the generalized eigenproblem solved densely in
// long double (64-bit mantissa: its own error on these models is far below double's).
// Flexible modes only (the rigid ones are constructed alike by both solvers); shapes at
// unit generalized mass, sign by the entry of largest magnitude.
void againstLongDouble(const structure::StickModel& s, const structure::ModeShapes& sh, int count, double& f,
                       double& shape) {
  const MatL K = s.K().cast<long double>(), M = s.M().cast<long double>();
  const Eigen::GeneralizedSelfAdjointEigenSolver<MatL> es(K, M);
  const int nr = static_cast<int>(std::count_if(sh.kind.begin(), sh.kind.end(),
                                                [](structure::ModeKind k) { return k != structure::ModeKind::Flexible; }));
  f = shape = 0;
  for (int j = nr; j < count; ++j) {
    const long double w = std::sqrt(es.eigenvalues()(j));
    f = std::max(f, static_cast<double>(std::abs(sh.omega(j) / w - 1)));
    Eigen::Matrix<long double, Eigen::Dynamic, 1> v = es.eigenvectors().col(j);
    v /= std::sqrt(s.symmetryFactor() * v.dot(M * v));
    const Eigen::VectorXd p = sh.phi.col(j);
    Eigen::Index at = 0;
    p.cwiseAbs().maxCoeff(&at);
    if ((v(at) > 0) != (p(at) > 0)) v = -v;
    shape = std::max(shape, (p - v.cast<double>()).cwiseAbs().maxCoeff() / p.cwiseAbs().maxCoeff());
  }
}

structure::StickModel model(const std::string& config, const std::vector<std::string>& sets) {
  return structure::StickModel(config::loadConfig(taxidyn::testing::sourceFile(config), sets).stick);
}

// Sparse against the long-double oracle, and against the dense solver in double.
void compare(const std::string& config, const std::vector<std::string>& sets, int count, double dense_limit) {
  const structure::StickModel s = model(config, sets);
  const structure::ModeShapes dense = structure::solveModes(s, count, EigenSolver::Dense);
  const structure::ModeShapes sparse = structure::solveModes(s, count, EigenSolver::Sparse);
  ASSERT_EQ(sparse.omega.size(), count);
  ASSERT_EQ(dense.omega.size(), s.dofs());
  double fs, ss, fd, sd;
  againstLongDouble(s, sparse, count, fs, ss);
  againstLongDouble(s, dense, count, fd, sd);
  double f = 0, sh = 0;
  for (int j = 0; j < count; ++j) {
    EXPECT_EQ(sparse.kind[j], dense.kind[j]) << config << " mode " << j;
    if (dense.omega(j) > 0) f = std::max(f, std::abs(sparse.omega(j) / dense.omega(j) - 1.0));
    EXPECT_NEAR(sparse.gen_mass(j), dense.gen_mass(j), 1e-10 * dense.gen_mass(j));
    sh = std::max(sh, (sparse.phi.col(j) - dense.phi.col(j)).cwiseAbs().maxCoeff() / dense.phi.col(j).cwiseAbs().maxCoeff());
  }
  std::printf("%s %s: %d DOFs, lowest %d modes against long double: sparse %.1e / %.1e, dense %.1e / %.1e "
              "(frequency / shape); sparse against dense %.1e / %.1e\n",
              config.c_str(), sets.empty() ? "" : sets[0].c_str(), s.dofs(), count, fs, ss, fd, sd, f, sh);
  EXPECT_LT(fs, 1e-10) << config;
  EXPECT_LT(ss, 1e-8) << config;
  EXPECT_LT(f, dense_limit) << config << ": against the dense solver";
  EXPECT_LT(sh, 1e-8) << config << ": against the dense solver";
}

}  // namespace

TEST(SparseModes, TheBeamsLowestModesAreTheDenseSolversModes) {
  compare("configs/reference-beam-am2.toml", {}, 14, 1e-10);
  // The double dense solver's own error reaches 5.7e-9 in the first flexible mode here
  // (against long double; the sparse one's 1.7e-11): it is no 1e-10 oracle at 242 DOFs.
  compare("configs/reference-beam-am2.toml", {"structure.elements=120"}, 40, 1e-8);
}

TEST(SparseModes, AStickModelsLowestModesAreTheDenseSolversModes) {
  compare("configs/stick-demo.toml", {}, 12, 1e-10);
  compare("configs/fighter-class-crater.toml", {}, 30, 1e-10);  // full model: bounce, pitch, roll
}

TEST(SparseModes, AutoSolvesOnlyTheModesALargeModelsRunUses) {
  const structure::StickModel s = model("configs/beam600-20ch.toml", {});
  EXPECT_EQ(structure::solveModes(s, 100).omega.size(), 100);  // sparse: 100 of 1202
  // Below structure::kSparseDofs DOFs, or most of the modes: dense, all of them.
  const structure::StickModel small = model("configs/reference-beam-am2.toml", {"structure.elements=120"});
  EXPECT_EQ(structure::solveModes(small, 14).omega.size(), small.dofs());
}

