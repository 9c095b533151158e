// The banded eigensolver (bisection and inverse iteration, band_eigen.hpp) on every mode
// and the sparse eigensolver (shift-invert Lanczos on the sparse matrices, issue 16) on
// the lowest, against the dense solver in long double, the oracle, and in double: the lowest modes of the 12- and 120-element beams and
// of stick models (the demo's, the fighter's full model with roll), frequencies to 1e-10
// relative and shapes to 1e-8 of their largest entry (both under the sign rule). The
// sparse solver also at high rank (up to n/2 modes; and Auto's sparse path on stick models
// of 400–500 DOFs, n/4 modes), where Lanczos alone is not (its error grows as λ/λ_1) and
// the refinement after it is what meets the limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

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

// The error of shape p against the oracle's mode j (at unit generalized mass, sign by
// p's entry of largest magnitude), relative to that entry.
double shapeError(const structure::StickModel& s, const MatL& M, const Eigen::GeneralizedSelfAdjointEigenSolver<MatL>& es,
                  int j, const Eigen::VectorXd& p) {
  Eigen::Matrix<long double, Eigen::Dynamic, 1> v = es.eigenvectors().col(j);
  v /= std::sqrt(s.symmetryFactor() * v.dot(M * v));
  Eigen::Index at = 0;
  p.cwiseAbs().maxCoeff(&at);
  if ((v(at) > 0) != (p(at) > 0)) v = -v;
  return (p - v.cast<double>()).cwiseAbs().maxCoeff() / p.cwiseAbs().maxCoeff();
}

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
    shape = std::max(shape, shapeError(s, M, es, j, sh.phi.col(j)));
  }
}

structure::StickModel model(const std::string& config, const std::vector<std::string>& sets) {
  return structure::StickModel(config::loadConfig(taxidyn::testing::sourceFile(config), sets).stick);
}

// A stick model's every element split into `pieces`, the new nodes after the given ones
// (so that the node-order bandwidth is far above kBandMax: Auto's sparse path for a
// model of ≥ kSparseDofs DOFs); the masses, sections and the sign rule's first node
// unchanged.
structure::StickModel subdivided(const std::string& config, int pieces) {
  structure::StickParams p = config::loadConfig(taxidyn::testing::sourceFile(config), {}).stick;
  std::vector<structure::StickElement> elements;
  for (const structure::StickElement& e : p.elements) {
    int from = e.a;
    for (int k = 1; k <= pieces; ++k) {
      int to = e.b;
      if (k < pieces) {
        const double t = static_cast<double>(k) / pieces;
        const structure::StickNode &na = p.nodes[e.a], &nb = p.nodes[e.b];
        p.nodes.push_back({e.name + "." + std::to_string(k), na.x + t * (nb.x - na.x), na.y + t * (nb.y - na.y)});
        to = static_cast<int>(p.nodes.size()) - 1;
      }
      structure::StickElement piece = e;
      piece.name = e.name + "/" + std::to_string(k);
      piece.a = from;
      piece.b = to;
      elements.push_back(piece);
      from = to;
    }
  }
  p.elements = std::move(elements);
  return structure::StickModel(p);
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

// The lowest `count` modes of `sh` (every flexible one of them) against the long-double
// oracle: frequencies to f_limit relative; shapes to 1e-8 of their largest entry where
// the eigenvalue is isolated (relative gap ≥ 1e-6 to both neighbours), and, for every
// mode, M-orthonormality (φᵢᵀMφⱼ − δᵢⱼ, whole aircraft) to 1e-10 and the residual
// ‖Kφ − λMφ‖∞ to 1e-9 of ‖K‖∞·‖φ‖∞ (what fixes a cluster's vectors: any basis of its
// space).
void everyModeAgainstLongDouble(const std::string& label, const structure::StickModel& s,
                                const structure::ModeShapes& sh, int count, double f_limit) {
  const Eigen::MatrixXd Kd(s.Ksparse()), Md(s.Msparse());  // a small model's K() and M(), exactly
  const MatL K = Kd.cast<long double>(), M = Md.cast<long double>();
  const Eigen::GeneralizedSelfAdjointEigenSolver<MatL> es(K, M);
  const int n = s.dofs();
  const int nr = static_cast<int>(std::count_if(sh.kind.begin(), sh.kind.end(),
                                                [](structure::ModeKind k) { return k != structure::ModeKind::Flexible; }));
  double f = 0, shape = 0, ortho = 0, resid = 0;
  int isolated = 0;
  const Eigen::MatrixXd G = s.symmetryFactor() * sh.phi.transpose() * Md * sh.phi;
  const double knorm = Kd.cwiseAbs().rowwise().sum().maxCoeff();
  for (int j = nr; j < count; ++j) {
    const long double l = es.eigenvalues()(j);
    f = std::max(f, static_cast<double>(std::abs(sh.omega(j) / std::sqrt(l) - 1)));
    for (int i = 0; i < count; ++i) ortho = std::max(ortho, std::abs(G(i, j) - (i == j ? 1.0 : 0.0)));
    const Eigen::VectorXd r = Kd * sh.phi.col(j) - sh.omega(j) * sh.omega(j) * (Md * sh.phi.col(j));
    resid = std::max(resid, r.cwiseAbs().maxCoeff() / (knorm * sh.phi.col(j).cwiseAbs().maxCoeff()));
    const long double below = j > nr ? es.eigenvalues()(j - 1) : 0, above = j + 1 < n ? es.eigenvalues()(j + 1) : 2 * l;
    if (std::min(l - below, above - l) < 1e-6L * l) continue;
    ++isolated;
    shape = std::max(shape, shapeError(s, M, es, j, sh.phi.col(j)));
  }
  std::printf("%s: %d DOFs, %s, lowest %d modes (λ up to %.1e·λ_1) against long double: frequency %.1e, shape %.1e "
              "(%d isolated), M-orthonormality %.1e, residual %.1e\n",
              label.c_str(), n, structure::eigenSolverName(sh.solver), count,
              static_cast<double>(es.eigenvalues()(count - 1) / es.eigenvalues()(nr)), f, shape, isolated, ortho, resid);
  EXPECT_LT(f, f_limit) << label;
  EXPECT_LT(shape, 1e-8) << label;
  EXPECT_LT(ortho, 1e-10) << label;
  EXPECT_LT(resid, 1e-9) << label;
}

// The banded solver's every mode against the long-double oracle (everyModeAgainstLongDouble).
void bandedAgainstLongDouble(const std::string& config, const std::vector<std::string>& sets, double f_limit) {
  const structure::StickModel s = model(config, sets);
  const structure::ModeShapes b = structure::solveModes(s, 0, EigenSolver::Banded);
  ASSERT_EQ(b.omega.size(), s.dofs());
  everyModeAgainstLongDouble(config + (sets.empty() ? "" : " " + sets[0]), s, b, s.dofs(), f_limit);
}

// The sparse path's lowest `count` modes against the long-double oracle, at high rank
// (eigenvalues up to 1e3–1e5 times the lowest: Lanczos alone is accurate relative to the
// lowest mode, its error in mode j ~1e-13·λ_j/λ_1): everyModeAgainstLongDouble's limits,
// frequencies to 1e-10. `how`: Sparse, or Auto on a model that reaches it.
void sparseAgainstLongDouble(const std::string& label, const structure::StickModel& s, int count, EigenSolver how) {
  const structure::ModeShapes sp = structure::solveModes(s, count, how);
  EXPECT_EQ(sp.solver, EigenSolver::Sparse) << label;
  ASSERT_EQ(sp.omega.size(), count) << label;
  everyModeAgainstLongDouble(label, s, sp, count, 1e-10);
}

}  // namespace

TEST(BandedModes, EveryModeOfTheBeamsIsTheLongDoubleSolversMode) {
  bandedAgainstLongDouble("configs/reference-beam-am2.toml", {}, 1e-10);
  bandedAgainstLongDouble("configs/reference-beam-am2.toml", {"structure.elements=120"}, 1e-10);
}

TEST(BandedModes, EveryModeOfAStickModelIsTheLongDoubleSolversMode) {
  bandedAgainstLongDouble("configs/stick-demo.toml", {}, 1e-10);
  bandedAgainstLongDouble("configs/fighter-class-crater.toml", {}, 1e-10);  // full model: roll, twin modes
}

TEST(BandedModes, TheLargeBeamsModesAreOrthonormalEigenpairs) {
  // 600 elements, all 1202 modes (Auto: banded; its accuracy against the oracle is the
  // 120-element beam's above, by the same code: Lanczos below the split, the band
  // solver above): M-orthonormal to 1e-10, residuals ‖Kφ − λMφ‖ to 1e-9 of ‖K‖·‖φ‖,
  // frequencies ascending, the lowest ones the sparse solver's to 1e-10.
  const structure::StickModel s = model("configs/beam600-20ch.toml", {});
  const structure::ModeShapes b = structure::solveModes(s, 0);
  ASSERT_EQ(b.omega.size(), s.dofs());
  const Eigen::SparseMatrix<double>& K = s.Ksparse();
  const Eigen::SparseMatrix<double>& M = s.Msparse();
  const Eigen::MatrixXd MP = M * b.phi;
  const Eigen::MatrixXd G = b.phi.transpose() * MP;
  const double knorm = Eigen::MatrixXd(K).cwiseAbs().rowwise().sum().maxCoeff();
  double ortho = 0, resid = 0;
  for (int j = 2; j < s.dofs(); ++j) {
    for (int i = 0; i < s.dofs(); ++i) ortho = std::max(ortho, std::abs(G(i, j) - (i == j ? 1.0 : 0.0)));
    const Eigen::VectorXd r = K * b.phi.col(j) - b.omega(j) * b.omega(j) * MP.col(j);
    resid = std::max(resid, r.cwiseAbs().maxCoeff() / (knorm * b.phi.col(j).cwiseAbs().maxCoeff()));
    if (j > 2) {
      EXPECT_GE(b.omega(j), b.omega(j - 1)) << "mode " << j;
    }
  }
  const structure::ModeShapes sp = structure::solveModes(s, 12, EigenSolver::Sparse);
  double f = 0;
  for (int j = 2; j < 12; ++j) f = std::max(f, std::abs(b.omega(j) / sp.omega(j) - 1.0));
  std::printf("beam600, banded, all modes: M-orthonormality %.1e, residual %.1e; lowest 10 against sparse %.1e\n",
              ortho, resid, f);
  EXPECT_LT(ortho, 1e-10);
  EXPECT_LT(resid, 1e-9);
  EXPECT_LT(f, 1e-10);
}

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

TEST(SparseModes, HighRankModesAreAccurateRelativeToTheirOwnEigenvalue) {
  // Lanczos's tolerance is relative to the lowest mode; the refinement after it makes
  // each mode's accuracy relative to its own (see sparseAgainstLongDouble). Explicitly
  // sparse on the small models, up to half their modes and beyond n/4.
  for (const char* config : {"configs/stick-demo.toml", "configs/fighter-class-crater.toml"}) {
    const structure::StickModel s = model(config, {});
    for (int count : {s.dofs() / 4, s.dofs() / 2}) sparseAgainstLongDouble(config, s, count, EigenSolver::Sparse);
  }
  // Auto on models large enough for the sparse path (≥ kSparseDofs DOFs, node-order
  // bandwidth > kBandMax), n/4 modes: the fighter's full model (near-twin symmetric and
  // antisymmetric modes) with every element in 5, its half-model in 7, the demo's in 9.
  // Lanczos alone (the three in this order): frequency 1.7e-10, 1.7e-7, 8.6e-10; isolated
  // shapes 1.9e-6, 7.7e-5, 1.3e-5; residual 1.9e-10, 4.1e-8, 3.6e-8. Refined,
  // the largest frequency errors (≤ 5e-11) are the lowest modes', Lanczos's still (below
  // kLanczosBelow·λ_max), where the oracle's own is ~1e-19·λ_max/λ_1 (λ_max/λ_1 ~ 1e9–2e10).
  for (const auto& [config, pieces] : {std::pair{"configs/fighter-class-crater.toml", 5},
                                       std::pair{"configs/fighter-class.toml", 7},
                                       std::pair{"configs/stick-demo.toml", 9}}) {
    const structure::StickModel big = subdivided(config, pieces);
    ASSERT_GE(big.dofs(), structure::kSparseDofs) << config;
    ASSERT_GT(structure::nodeOrderBandwidth(big), structure::kBandMax) << config;
    sparseAgainstLongDouble(std::string(config) + ", elements in " + std::to_string(pieces), big, big.dofs() / 4,
                            EigenSolver::Auto);
  }
}

TEST(SparseModes, AutoSolvesOnlyTheModesALargeModelsRunUses) {
  const structure::StickModel s = model("configs/beam600-20ch.toml", {});
  const structure::ModeShapes few = structure::solveModes(s, 100);
  EXPECT_EQ(few.omega.size(), 100);  // 100 of 1202
  // A banded model goes to the band solver however few modes it wants (its lowest
  // modes by Lanczos below the split): Lanczos alone is 4e-8 off in frequency and 6e-6
  // in shape at the 100th mode (its error grows as λ/λ_1), the band solver is not.
  EXPECT_EQ(few.solver, structure::EigenSolver::Banded);
  // And the modes do not depend on how many are asked for: the lowest 100 of 300 are
  // the 100 (the same iteration for each; 1e-12 allows for another split).
  const structure::ModeShapes more = structure::solveModes(s, 300);
  double f = 0, sh = 0;
  for (int j = 3; j < 100; ++j) {
    f = std::max(f, std::abs(few.omega(j) / more.omega(j) - 1));
    sh = std::max(sh, (few.phi.col(j) - more.phi.col(j)).cwiseAbs().maxCoeff() / more.phi.col(j).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(f, 1e-12);
  EXPECT_LT(sh, 1e-12);
  // Below structure::kSparseDofs DOFs, or most of the modes: dense, all of them.
  const structure::StickModel small = model("configs/reference-beam-am2.toml", {"structure.elements=120"});
  EXPECT_EQ(structure::solveModes(small, 14).omega.size(), small.dofs());
}

