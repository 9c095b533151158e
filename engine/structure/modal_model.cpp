#include "taxidyn/structure/modal_model.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/text.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/structure/band_eigen.hpp"
#include "taxidyn/structure/grid_model.hpp"

namespace taxidyn::structure {

const char* modeKindName(ModeKind k) {
  switch (k) {
    case ModeKind::Bounce: return "bounce";
    case ModeKind::Pitch: return "pitch";
    case ModeKind::Roll: return "roll";
    case ModeKind::Flexible: return "flexible";
  }
  return "?";
}

const char* recoveryName(Recovery r) { return r == Recovery::ModeDisplacement ? "md" : "fs"; }

const char* cutLoadUnit(CutLoad l) { return l == CutLoad::Shear ? "force" : "force*length"; }

const char* pointQuantityName(PointQuantity q) {
  switch (q) {
    case PointQuantity::Displacement: return "w";
    case PointQuantity::Acceleration: return "acc";
    case PointQuantity::AccelerationG: return "acc_g";
  }
  return "?";
}

const char* pointQuantityUnit(PointQuantity q) {
  switch (q) {
    case PointQuantity::Displacement: return "length";
    case PointQuantity::Acceleration: return "length/time^2";
    case PointQuantity::AccelerationG: return "g";
  }
  return "";
}

std::string fingerprint(const ModelRequest& r) {
  std::string f = "gears:";
  auto num = [&](double v) {
    appendShortest(f, v);
    f += ',';
  };
  for (int g : r.gear_nodes) num(g);
  f += "\nlift:";
  num(r.lift_inputs);
  f += "\ncuts:";
  for (const CutParams& c : r.cuts) {
    appendQuoted(f, c.name);
    f += ',';
    for (double v : {static_cast<double>(c.element), static_cast<double>(c.node), static_cast<double>(c.free_body),
                     static_cast<double>(c.load), c.axis_x, c.axis_y, c.beyond ? 1.0 : 0.0, c.components ? 1.0 : 0.0})
      num(v);
    f += '[';
    for (int g : c.grids) num(g);
    f += ']';
  }
  f += "\nrecovery:";
  for (Recovery x : r.recovery) num(static_cast<double>(x));
  f += "\npoints:";
  for (const PointParams& p : r.points) {
    appendQuoted(f, p.name);
    f += ',';
    num(p.node);
    num(p.dx);
    num(p.dy);
    for (PointQuantity q : p.quantities) num(static_cast<double>(q));
  }
  return f;
}

std::vector<int> ModalModel::flexible() const {
  std::vector<int> f;
  for (int j = 0; j < modes(); ++j) {
    if (!isRigid(j)) f.push_back(j);
  }
  return f;
}

ModalModel ModalModel::truncated(int p) const {
  ModalModel m = *this;
  m.kind.resize(p);
  m.rigid.clear();
  for (int j : rigid) {
    if (j < p) m.rigid.push_back(j);
  }
  m.omega = omega.head(p);
  m.zeta = zeta.head(p);
  m.gen_mass = gen_mass.head(p);
  m.applied = applied.head(p);
  m.gear_rows = gear_rows.leftCols(p);
  if (hasLift()) m.lift_row = lift_row.head(p);
  m.map_q = map_q.leftCols(p);
  m.map_v = map_v.leftCols(p);
  m.map_a = map_a.leftCols(p);
  return m;
}

void ModalModel::foldLiftInputs(int extra, const std::vector<double>& weight) {
  const int ng = gears() - extra;
  lift_row.setZero(modes());
  map_l.setZero(channels());
  for (int i = 0; i < gears(); ++i) {
    if (weight[i] == 0.0) continue;
    lift_row += weight[i] * participation(i);
    map_l += weight[i] * map_f.col(i);
  }
  gear_rows.conservativeResize(ng, Eigen::NoChange);
  gear_count.resize(ng);
  map_f.conservativeResize(Eigen::NoChange, ng);
}

void ModalModel::addForceComponents(int c) {
  const int nc = channels(), n = modes(), ng = gears();
  const bool lift = hasLift();
  const int extra = lift ? 5 : 4;
  // Channel c's blocks, one per new row (gear, inertia, damping, weight, lift).
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(extra, n), v = q, a = q, f = Eigen::MatrixXd::Zero(extra, ng);
  Eigen::VectorXd k = Eigen::VectorXd::Zero(extra), l = k;
  f.row(0) = map_f.row(c);
  a.row(1) = map_a.row(c);
  v.row(2) = map_v.row(c);
  k(3) = map_c(c);
  if (lift) l(4) = map_l(c);
  auto insert = [&](Eigen::MatrixXd& m, const Eigen::MatrixXd& rows) {
    Eigen::MatrixXd out(nc + extra, m.cols());
    out << m.topRows(c + 1), rows, m.bottomRows(nc - c - 1);
    m = std::move(out);
  };
  auto insertV = [&](Eigen::VectorXd& m, const Eigen::VectorXd& rows) {
    Eigen::VectorXd out(nc + extra);
    out << m.head(c + 1), rows, m.tail(nc - c - 1);
    m = std::move(out);
  };
  insert(map_q, q);
  insert(map_v, v);
  insert(map_a, a);
  insert(map_f, f);
  insertV(map_c, k);
  if (lift) insertV(map_l, l);
  const char* parts[] = {"gear", "inertia", "damping", "weight", "lift"};
  const std::string name = channel_names[c], unit = channel_units[c];
  for (int i = 0; i < extra; ++i) {
    channel_names.insert(channel_names.begin() + c + 1 + i, name + "." + parts[i]);
    channel_units.insert(channel_units.begin() + c + 1 + i, unit);
  }
}

namespace {

// Sign rule (docs/model.md §3) on the mode's w, a and b at the nodes in their order (absent
// DOFs as zeros).
void fixSign(const StickModel& s, Eigen::Ref<Eigen::VectorXd> v) {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(s.nodes()), a = w, b = w;
  for (int k = 0; k < s.nodes(); ++k) {
    w(k) = v(s.dof(k, Dof::W));
    a(k) = v(s.dof(k, Dof::A));
    if (s.dof(k, Dof::B) >= 0) b(k) = v(s.dof(k, Dof::B));
  }
  if (signRuleFactor(w, a, b, s.size()) < 0) v = -v;
}

}  // namespace

namespace {

// P·(K − σM)⁻¹·x for Spectra's shift-invert mode, by a sparse LDLᵀ factorization (with
// σ < 0 and K positive semi-definite, K − σM is positive definite), where P removes the
// rigid modes' part (P = I − Φr·(ΦrᵀMΦr)⁻¹·(MΦr)ᵀ, M-orthogonal): the iteration sees the
// flexible modes only, and the solve's round-off along the rigid modes, amplified by
// 1/|σ|, goes with them.
class FlexibleShiftInvert {
 public:
  using Scalar = double;
  FlexibleShiftInvert(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
                      const Eigen::MatrixXd& rigid)
      : K_(K), M_(M), rigid_(rigid), m_rigid_(M * rigid) {
    g_inv_ = (rigid_.transpose() * m_rigid_).inverse();
  }
  Eigen::Index rows() const { return K_.rows(); }
  Eigen::Index cols() const { return K_.cols(); }
  void set_shift(double sigma) {
    ldlt_.compute(K_ - sigma * M_);
    if (ldlt_.info() != Eigen::Success)
      throw std::runtime_error("the sparse eigensolver could not factor K − σM (σ = " + shortest(sigma) + ")");
  }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<const Eigen::VectorXd> in(x, rows());
    Eigen::Map<Eigen::VectorXd> out(y, rows());
    out = ldlt_.solve(in);
    out -= rigid_ * (g_inv_ * (m_rigid_.transpose() * out));
  }

 private:
  const Eigen::SparseMatrix<double>& K_;
  const Eigen::SparseMatrix<double>& M_;
  Eigen::MatrixXd rigid_, m_rigid_, g_inv_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
};

// Any σ < 0 keeps K − σM definite (the rigid modes are projected out, so it need not be
// near them); the first flexible modes of an aircraft are at ω² ~ 1–1e4 (rad/s)².
constexpr double kShift = -0.1;
// The split between Lanczos's modes and the band solver's (the banded path) or the
// refined ones (the sparse path, refineFlexible), relative to λ_max: on the 600-element
// beam Lanczos's own error grows to 1e-10 at its 25th mode (tolerance
// relative to the lowest), the band solver's falls below 5e-12 from the 10th
// (~λ_max·1e-9) on, against the long-double dense solver.
constexpr double kLanczosBelow = 1e-9;

// The lowest `count` flexible eigenpairs of K φ = λ M φ (M-orthogonal to `rigid`),
// ascending, by shift-invert Lanczos.
void lowestFlexible(const Eigen::SparseMatrix<double>& Ks, const Eigen::SparseMatrix<double>& Ms,
                    const Eigen::MatrixXd& rigid, int count, Eigen::VectorXd& lam, Eigen::MatrixXd& vec) {
  FlexibleShiftInvert op(Ks, Ms, rigid);
  Spectra::SparseSymMatProd<double> bop(Ms);
  const int n = static_cast<int>(Ks.rows());
  const int ncv = std::min(n - static_cast<int>(rigid.cols()), std::max(2 * count + 1, count + 20));
  Spectra::SymGEigsShiftSolver<FlexibleShiftInvert, Spectra::SparseSymMatProd<double>, Spectra::GEigsMode::ShiftInvert>
      eigs(op, bop, count, ncv, kShift);
  // A start vector without rigid content (Spectra's default is random: the same every run).
  Eigen::VectorXd v0 = Eigen::VectorXd::LinSpaced(n, 1.0, 2.0).array().sin();
  Eigen::VectorXd p0(n);
  op.set_shift(kShift);
  op.perform_op(v0.data(), p0.data());
  eigs.init(p0.data());
  eigs.compute(Spectra::SortRule::LargestMagn, 1000, 1e-13);
  if (eigs.info() != Spectra::CompInfo::Successful)
    throw std::runtime_error("the sparse eigensolver did not converge for the lowest " + std::to_string(count) + " modes");
  const Eigen::VectorXd l = eigs.eigenvalues();
  const Eigen::MatrixXd v = eigs.eigenvectors();
  std::vector<int> order(static_cast<size_t>(l.size()));
  for (int i = 0; i < l.size(); ++i) order[static_cast<size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return l(a) < l(b); });
  lam.resize(l.size());
  vec.resize(n, l.size());
  for (int i = 0; i < l.size(); ++i) {
    lam(i) = l(order[static_cast<size_t>(i)]);
    vec.col(i) = v.col(order[static_cast<size_t>(i)]);
  }
}

using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

// A·X summed in long double (A symmetric, both triangles stored: column c is row c).
MatL productL(const Eigen::SparseMatrix<double>& A, const Eigen::MatrixXd& X) {
  MatL Y = MatL::Zero(A.rows(), X.cols());
  for (int c = 0; c < A.outerSize(); ++c) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, c); it; ++it) {
      const long double a = it.value();
      for (int j = 0; j < X.cols(); ++j) Y(c, j) += a * X(it.row(), j);
    }
  }
  return Y;
}

// X ← X − V·((MV)ᵀX), twice (V M-orthonormal, MV = M·V): X M-orthogonal to V's columns.
void removeSpan(const Eigen::MatrixXd& V, const Eigen::MatrixXd& MV, Eigen::MatrixXd& X) {
  if (V.cols() == 0) return;
  for (int pass = 0; pass < 2; ++pass) X -= V * (MV.transpose() * X);
}

// Modes closer than this (relative) are one cluster, refined as a block (Rayleigh–Ritz
// on their common space: a near-twin pair's vectors are any M-orthonormal basis of it).
constexpr double kTogether = 1e-4;
// A group's shift: this far (relative) below its lowest eigenvalue (Lanczos's values
// are within ~1e-7 of it); the next clusters join the group while its top converges
// at least by kShare a step against the first eigenvalue above it.
constexpr double kBelowFirst = 1e-6;
constexpr double kShare = 0.05;

// The flexible eigenpairs (lam ascending, vec's columns; from Lanczos, whose tolerance
// is relative to the lowest mode: the error of mode j grows as λ_j/λ_1) refined so that
// each is accurate relative to its own eigenvalue, in the way of band_eigen.cpp's
// refinement: the modes from kLanczosBelow·λ_max up in groups of neighbouring clusters,
// one sparse LDLᵀ of K − σM a group at σ just below its lowest eigenvalue, then steps X ← X − P(K − σM)⁻¹R with the
// residual R = KX − MXΘ summed in long double (inverse iteration in correction form:
// the component of a mode k outside the group shrinks by (θ − σ)/(λ_k − σ) a step, and
// the solve's round-off is relative to the correction, not to the vector), P removing
// the group's own span, each followed by Rayleigh–Ritz on the group in long double, the
// iterate kept M-orthogonal to the rigid modes and to the refined modes below whose
// components the shift would amplify. The inertia of each LDLᵀ checks that Lanczos
// missed no eigenvalue below the group. Returns the number of factorizations.
int refineFlexible(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
                   const Eigen::MatrixXd& rigid, Eigen::VectorXd& lam, Eigen::MatrixXd& vec) {
  const int nf = static_cast<int>(lam.size()), nr = static_cast<int>(rigid.cols());
  Eigen::MatrixXd R = rigid;
  for (int c = 0; c < nr; ++c) {
    for (int pass = 0; pass < 2; ++pass) {
      for (int k = 0; k < c; ++k) R.col(c) -= R.col(k).dot(M * R.col(c)) * R.col(k);
    }
    R.col(c) /= std::sqrt(R.col(c).dot(M * R.col(c)));
  }
  const Eigen::MatrixXd MR = M * R;
  auto clusterEnd = [&](int i) {
    while (i + 1 < nf && lam(i + 1) - lam(i) <= kTogether * lam(i + 1)) ++i;
    return i;
  };
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
  Eigen::SparseMatrix<double> A = K - lam(0) * M;
  ldlt.analyzePattern(A);
  int factorizations = 0;
  // A bound above the spectrum (within a factor 4 of λ_max, as spectrumTop): from
  // max K_ii/M_ii (a Rayleigh quotient, ≤ λ_max) up until K − τM is negative definite.
  double top = lam(nf - 1);
  for (int i = 0; i < K.rows(); ++i) top = std::max(top, K.coeff(i, i) / M.coeff(i, i));
  for (int k = 0;; ++k, top *= 4.0) {
    if (k > 200) throw std::runtime_error("the sparse eigensolver found no upper bound of the spectrum");
    A = K - top * M;
    ldlt.factorize(A);
    ++factorizations;
    if (ldlt.info() == Eigen::Success && (ldlt.vectorD().array() < 0).count() == K.rows()) break;
  }
  // The modes below kLanczosBelow·λ_max stay Lanczos's: accurate relative to their own
  // eigenvalue already, where a quotient or residual of the vector, even in long
  // double, would lose ~1e-19·λ_max/λ to cancellation (the banded path's split).
  int first = 0;
  while (first < nf && lam(first) < kLanczosBelow * top) ++first;
  for (int a = first; a < nf;) {
    int b = clusterEnd(a);
    double sigma = lam(a) * (1 - kBelowFirst);
    while (b + 1 < nf) {
      const int c = clusterEnd(b + 1);
      // Not into the last cluster (its neighbour above is unknown), nor past kShare.
      if (c + 1 >= nf || lam(c) - sigma > kShare * (lam(c + 1) - sigma)) break;
      b = c;
    }
    const int g = b - a + 1;
    // Factor, with exactly nr + a eigenvalues below σ (the rigid modes' and the refined
    // ones'): if more, σ is lowered (Lanczos's λ_a high, or a missed eigenvalue just
    // below it); fewer is an error (Lanczos missed some below); a failed factorization
    // (a zero pivot: no pivoting) moves σ a little.
    bool factored = false;
    for (int attempt = 0; attempt < 6 && !factored; ++attempt) {
      A = K - sigma * M;
      ldlt.factorize(A);
      ++factorizations;
      const Eigen::VectorXd& d = ldlt.vectorD();
      if (ldlt.info() != Eigen::Success || !d.allFinite()) {
        sigma *= 1 - kBelowFirst;
        continue;
      }
      const int below = static_cast<int>((d.array() < 0).count());
      if (below == nr + a) {
        factored = true;
      } else if (below > nr + a) {
        sigma = a > 0 ? std::max(sigma - (lam(a) - sigma) * 10, 0.5 * (sigma + lam(a - 1))) : 0.5 * sigma;
      } else {
        throw std::runtime_error("the sparse eigensolver missed eigenvalues: " + std::to_string(below - nr) +
                                 " flexible ones below ω² = " + shortest(sigma) + ", " + std::to_string(a) + " found");
      }
    }
    if (!factored)
      throw std::runtime_error("the sparse eigensolver could not factor K − σM near ω² = " + shortest(lam(a)) +
                               " to refine modes " + std::to_string(a + nr + 1) + "–" + std::to_string(b + nr + 1));
    // The refined modes below whose components a step would not damp by kShare.
    int low = a;
    while (low > 0 && lam(b) - sigma > kShare * (sigma - lam(low - 1))) --low;
    Eigen::MatrixXd V = vec.middleCols(low, a - low);
    for (int c = 0; c < V.cols(); ++c) V.col(c) /= std::sqrt(V.col(c).dot(M * V.col(c)));  // Lanczos's too
    const Eigen::MatrixXd MV = M * V;
    Eigen::MatrixXd X = vec.middleCols(a, g);
    Eigen::Matrix<long double, Eigen::Dynamic, 1> theta;
    double last = std::numeric_limits<double>::infinity();
    bool done = false;
    for (int it = 0;; ++it) {
      removeSpan(R, MR, X);
      removeSpan(V, MV, X);
      // Rayleigh–Ritz on the group's span in long double: X M-orthonormal, XᵀKX = Θ.
      MatL KX = productL(K, X), MX = productL(M, X);
      const MatL Xl = X.cast<long double>();
      MatL gk = Xl.transpose() * KX, gm = Xl.transpose() * MX;
      gk = (0.5L * (gk + gk.transpose())).eval();
      gm = (0.5L * (gm + gm.transpose())).eval();
      const Eigen::GeneralizedSelfAdjointEigenSolver<MatL> es(gk, gm);
      if (es.info() != Eigen::Success)
        throw std::runtime_error("the sparse eigensolver's refinement lost modes " + std::to_string(a + nr + 1) + "–" +
                                 std::to_string(b + nr + 1) + " (their vectors became dependent)");
      const MatL& C = es.eigenvectors();
      theta = es.eigenvalues();
      X = (Xl * C).cast<double>();
      if (done) break;
      if (it == 60)
        throw std::runtime_error("the sparse eigensolver's refinement did not converge for modes " +
                                 std::to_string(a + nr + 1) + "–" + std::to_string(b + nr + 1));
      KX = KX * C;
      MX = MX * C;
      Eigen::MatrixXd r(X.rows(), g);
      for (int j = 0; j < g; ++j) r.col(j) = (KX.col(j) - theta(j) * MX.col(j)).cast<double>();
      Eigen::MatrixXd D = ldlt.solve(r);
      // Off the group's span (its own components are Rayleigh–Ritz's, and near σ a
      // step would blow them up), and off the rigid modes.
      D -= X * (MX.cast<double>().transpose() * D);
      removeSpan(R, MR, D);
      double corr = 0;
      for (int j = 0; j < g; ++j) corr = std::max(corr, D.col(j).cwiseAbs().maxCoeff() / X.col(j).cwiseAbs().maxCoeff());
      X -= D;
      // Converged at 1e-13, or at the round-off floor (the step stops shrinking).
      done = corr <= 1e-13 || (corr <= 1e-10 && corr > 0.5 * last);
      last = corr;
    }
    for (int j = 0; j < g; ++j) lam(a + j) = static_cast<double>(theta(j));
    vec.middleCols(a, g) = X;
    a = b + 1;
  }
  return factorizations;
}

// K and M in node order as band matrices (kd: nodeOrderBandwidth).
void bandMatrices(const StickModel& s, const std::vector<int>& order, int kd, SymBand& K, SymBand& M) {
  const int n = s.dofs();
  K = SymBand(n, kd);
  M = SymBand(n, kd);
  std::vector<int> pos(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) pos[static_cast<size_t>(order[static_cast<size_t>(i)])] = i;
  auto put = [&](SymBand& B, int r, int c, double v) {
    const int i = pos[static_cast<size_t>(r)], j = pos[static_cast<size_t>(c)];
    if (i >= j) B.at(i, j) = v;
  };
  for (const auto* pair : {&s.Ksparse(), &s.Msparse()}) {
    SymBand& B = pair == &s.Ksparse() ? K : M;
    for (int c = 0; c < pair->outerSize(); ++c) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(*pair, c); it; ++it) put(B, static_cast<int>(it.row()), c, it.value());
    }
  }
}

// A flexible mode at zero frequency (a mechanism): the large models' check() leaves it to
// the eigensolvers.
void refuseMechanism(const StickModel& s, double lambda) {
  if (!(lambda > 1e-6 * std::abs(kShift)))
    throw ConfigError("", s.params().key,
                      "the stiffness is singular beyond the rigid-body modes (a flexible mode at ω² = " +
                          shortest(lambda) + "); expected a structure held together (a mechanism: an element "
                          "without gj?)");
}

}  // namespace

int nodeOrderBandwidth(const StickModel& s, std::vector<int>* order) {
  std::vector<int> ord, pos(static_cast<size_t>(s.dofs()), -1);
  for (int k = 0; k < s.nodes(); ++k) {
    for (Dof d : {Dof::W, Dof::A, Dof::B}) {
      const int g = s.dof(k, d);
      if (g < 0) continue;
      pos[static_cast<size_t>(g)] = static_cast<int>(ord.size());
      ord.push_back(g);
    }
  }
  int kd = 2;  // a node's own DOFs (lumped masses on arms couple them)
  for (int e = 0; e < s.elements(); ++e) {
    const Eigen::Matrix<int, 6, 1> d = s.nodeDofs(e);
    int lo = s.dofs(), hi = -1;
    for (int k = 0; k < 6; ++k) {
      if (d(k) < 0) continue;
      lo = std::min(lo, pos[static_cast<size_t>(d(k))]);
      hi = std::max(hi, pos[static_cast<size_t>(d(k))]);
    }
    kd = std::max(kd, hi - lo);
  }
  if (order) *order = std::move(ord);
  return std::min(kd, s.dofs() - 1);
}

const char* eigenSolverName(EigenSolver how) {
  switch (how) {
    case EigenSolver::Auto: return "auto";
    case EigenSolver::Dense: return "dense";
    case EigenSolver::Sparse: return "sparse";
    case EigenSolver::Banded: return "banded";
  }
  return "?";
}

ModeShapes solveModes(const StickModel& s, int count, EigenSolver how) {
  const int n = s.dofs();
  const double sym = s.symmetryFactor();
  const bool roll = s.hasB() && !s.params().symmetric;
  const int nr = roll ? 3 : 2;
  if (how == EigenSolver::Auto) {
    how = EigenSolver::Dense;
    if (n >= kSparseDofs && nodeOrderBandwidth(s) <= kBandMax) {
      how = EigenSolver::Banded;
    } else if (n >= kSparseDofs && count > 0 && 4 * count <= n) {
      how = EigenSolver::Sparse;
    }
  }
  const bool sparse = how == EigenSolver::Sparse;
  const bool banded = how == EigenSolver::Banded;
  // M·v: by the dense matrix on the dense path (its arithmetic as it always was), the
  // sparse one on the others (a large model has no dense matrices).
  auto Mv = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    if (sparse || banded) return s.Msparse() * v;
    return s.M() * v;
  };

  // Rigid modes, constructed: bounce (w = 1), pitch about the cg (w = x − x_cg, a = 1),
  // roll about the cg (w = y − y_cg, b = 1). Pitch is the x field made M-orthogonal to
  // bounce (that is what x_cg does); roll is Gram–Schmidt against both.
  const int nm = sparse   ? std::clamp(count, nr + 1, n - 1)
                 : banded ? (count > 0 ? std::clamp(count, nr + 1, n) : n)
                          : n;  // modes returned
  ModeShapes out;
  out.solver = how;
  out.phi.setZero(n, nm);
  out.kind.assign(nm, ModeKind::Flexible);
  out.omega.setZero(nm);
  out.gen_mass.setOnes(nm);
  out.kind[0] = ModeKind::Bounce;
  out.kind[1] = ModeKind::Pitch;
  for (int k = 0; k < s.nodes(); ++k) {
    const StickNode& nd = s.params().nodes[k];
    out.phi(s.dof(k, Dof::W), 0) = 1.0;
    out.phi(s.dof(k, Dof::W), 1) = nd.x - s.xcg();
    out.phi(s.dof(k, Dof::A), 1) = 1.0;
    if (roll) {
      out.phi(s.dof(k, Dof::W), 2) = nd.y - s.ycg();
      if (s.dof(k, Dof::B) >= 0) out.phi(s.dof(k, Dof::B), 2) = 1.0;
    }
  }
  Eigen::VectorXd mr(nr);  // φᵀMφ of the structure as given (half, in a half-model)
  mr(0) = out.phi.col(0).dot(Mv(out.phi.col(0)));
  mr(1) = out.phi.col(1).dot(Mv(out.phi.col(1)));
  if (roll) {
    out.kind[2] = ModeKind::Roll;
    for (int r = 0; r < 2; ++r) {
      out.phi.col(2) -= (out.phi.col(r).dot(Mv(out.phi.col(2))) / mr(r)) * out.phi.col(r);
    }
    mr(2) = out.phi.col(2).dot(Mv(out.phi.col(2)));
  }
  for (int r = 0; r < nr; ++r) out.gen_mass(r) = sym * mr(r);

  // Flexible modes: the generalized eigenproblem; its lowest nr span the rigid space.
  // Their vectors go into out.phi's columns nr … nm − 1 (the band solver's straight
  // there: no second DOFs × modes copy), lam(j − nr) their eigenvalues.
  Eigen::VectorXd lam(nm - nr);
  if (sparse) {
    Eigen::MatrixXd vec;
    // Lanczos, then each mode from kLanczosBelow·λ_max up refined relative to its own
    // eigenvalue (Lanczos's error grows as λ/λ_1).
    lowestFlexible(s.Ksparse(), s.Msparse(), out.phi.leftCols(nr), nm - nr, lam, vec);
    refuseMechanism(s, lam(0));
    refineFlexible(s.Ksparse(), s.Msparse(), out.phi.leftCols(nr), lam, vec);
    out.phi.rightCols(nm - nr) = vec;
  } else if (banded) {
    std::vector<int> order;
    const int kd = nodeOrderBandwidth(s, &order);
    SymBand K, M;
    bandMatrices(s, order, kd, K, M);
    Eigen::MatrixXd rigid(n, nr);
    for (int i = 0; i < n; ++i) rigid.row(i) = out.phi.block(order[static_cast<size_t>(i)], 0, 1, nr);
    // The lowest modes, below kLanczosBelow·λ_max, by shift-invert Lanczos (its shift
    // away from them: accurate relative to each eigenvalue); the others by the band
    // solver (band_eigen.hpp), whose refinement and long-double Rayleigh quotient leave
    // an error growing as λ_max/λ below the split.
    const double low = lowestAbove(K, M, rigid, kShift);
    refuseMechanism(s, low);
    const double split = kLanczosBelow * spectrumTop(K, M, low);
    const int nf = nm - nr;
    const int below = split > low ? eigenvaluesBelow(K, M, split) - nr : 0;
    const int nl = std::clamp(below, 0, std::min(nf, n - nr - 1));
    if (nl > 0) {
      Eigen::VectorXd lam_l;
      Eigen::MatrixXd vec_l;
      lowestFlexible(s.Ksparse(), s.Msparse(), out.phi.leftCols(nr), nl, lam_l, vec_l);
      lam.head(nl) = lam_l;
      out.phi.middleCols(nr, nl) = vec_l;
    }
    // In node order first, then each column permuted to DOF order.
    auto band = out.phi.middleCols(nr + nl, nf - nl);
    try {
      lam.tail(nf - nl) = bandEigenpairs(K, M, nr + nl, nf - nl, nl > 0 ? split : 0.5 * low, band).lambda;
    } catch (const std::runtime_error& x) {
      throw std::runtime_error(std::string("the banded eigensolver failed: ") + x.what());
    }
    Eigen::VectorXd col(n);
    for (int c = 0; c < nf - nl; ++c) {
      col = band.col(c);
      for (int i = 0; i < n; ++i) band(order[static_cast<size_t>(i)], c) = col(i);
    }
  } else {
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(s.K(), s.M());
    lam = es.eigenvalues().tail(n - nr);
    out.phi.rightCols(n - nr) = es.eigenvectors().rightCols(n - nr);
    if (!s.dense() && n > nr) refuseMechanism(s, lam(0));
  }
  for (int j = nr; j < nm; ++j) {
    Eigen::VectorXd v = out.phi.col(j);
    // Remove any rigid content left by round-off, then unit generalized mass (whole aircraft).
    for (int r = 0; r < nr; ++r) v -= (out.phi.col(r).dot(Mv(v)) / mr(r)) * out.phi.col(r);
    const double vmv = v.dot(Mv(v));
    v /= std::sqrt(sym == 1.0 ? vmv : sym * vmv);
    fixSign(s, v);
    out.phi.col(j) = v;
    out.omega(j) = std::sqrt(std::max(lam(j - nr), 0.0));
  }
  return out;
}

namespace {

// The parts of a tree on either side of a cut: nodes and elements of the free body.
struct FreeBodySets {
  std::vector<char> node, element;
};

FreeBodySets freeBody(const StickModel& s, const CutParams& cut, const std::string& key) {
  const StickElement& ce = s.params().elements[cut.element];
  const int other = ce.a == cut.node ? ce.b : ce.a;
  FreeBodySets fb{std::vector<char>(s.nodes(), 0), std::vector<char>(s.elements(), 0)};
  // Grow from the free body's seed through every element but the cut one.
  const int seed = cut.free_body == FreeBody::NodeSide ? cut.node : other;
  const int excluded = cut.free_body == FreeBody::NodeSide ? other : cut.node;
  fb.node[seed] = 1;
  for (bool grew = true; grew;) {
    grew = false;
    for (int e = 0; e < s.elements(); ++e) {
      if (e == cut.element || fb.element[e]) continue;
      const StickElement& el = s.params().elements[e];
      if (fb.node[el.a] || fb.node[el.b]) {
        fb.element[e] = 1;
        fb.node[el.a] = fb.node[el.b] = 1;
        grew = true;
      }
    }
  }
  if (fb.node[excluded])
    throw ConfigError("", key,
                      "the structure has a loop through element " + ce.name +
                          ", so a cut there does not split it; expected a tree for force summation (or recovery = [\"md\"])");
  if (cut.free_body == FreeBody::ElementSide) fb.element[cut.element] = 1;
  return fb;
}

// Rigid virtual motion of the free body for a load component: translation (V),
// rotation about the normal through the cut point (M), about the axis (T).
Eigen::Vector3d virtualMotion(const StickModel& s, const CutParams& cut, int node) {
  if (cut.load == CutLoad::Shear) return {1.0, 0.0, 0.0};
  const Eigen::Vector2d e = s.direction(cut.element);
  const Eigen::Vector2d d = cut.load == CutLoad::Moment ? e : Eigen::Vector2d(-e.y(), e.x());
  const StickNode& p = s.params().nodes[node];
  const StickNode& c = s.params().nodes[cut.node];
  return {d.x() * (p.x - c.x) + d.y() * (p.y - c.y), d.x(), d.y()};
}

// The cut's component of the element's local end forces: V is the force of the other
// part on the free body; M and T are the element's own (sagging, twisting) at that end.
Eigen::Matrix<double, 6, 1> cutSelector(const StickModel& s, const CutParams& cut) {
  const bool at_b = cut.node == s.params().elements[cut.element].b;
  Eigen::Matrix<double, 6, 1> sel = Eigen::Matrix<double, 6, 1>::Zero();
  if (cut.load == CutLoad::Shear) sel(at_b ? 2 : 0) = cut.free_body == FreeBody::ElementSide ? 1.0 : -1.0;
  if (cut.load == CutLoad::Moment) sel(at_b ? 3 : 1) = at_b ? 1.0 : -1.0;
  if (cut.load == CutLoad::Torsion) sel(at_b ? 5 : 4) = at_b ? 1.0 : -1.0;
  return sel;
}

class MapBuilder {
 public:
  MapBuilder(const StickModel& s, const ModeShapes& sh, const ModalModel& m, ModalModel& out)
      : s_(s), sh_(sh), m_(m), out_(out) {}

  // Row of w at a node plus a rigid arm.
  Eigen::RowVectorXd pointRow(int node, double dx, double dy) const {
    Eigen::RowVectorXd r = sh_.phi.row(s_.dof(node, Dof::W));
    if (dx != 0.0) r += dx * sh_.phi.row(s_.dof(node, Dof::A));
    if (dy != 0.0 && s_.dof(node, Dof::B) >= 0) r += dy * sh_.phi.row(s_.dof(node, Dof::B));
    return r;
  }

  int addRow(const std::string& name, const std::string& unit) {
    out_.channel_names.push_back(name);
    out_.channel_units.push_back(unit);
    return static_cast<int>(out_.channel_names.size()) - 1;
  }

  void addCut(const CutParams& cut, Recovery rec, const std::vector<int>& gear_nodes, const std::string& key) {
    const int row = addRow(cut.name + "." + recoveryName(rec), cutLoadUnit(cut.load));
    const StickElement& ce = s_.params().elements[cut.element];
    const bool at_b = cut.node == ce.b;
    // Whole aircraft: a half-model's centreline elements carry both halves.
    const double mu = s_.onCentreline(ce) ? 2.0 : 1.0;
    if (rec == Recovery::ModeDisplacement) {
      // md: the cut's row of k_e·u_e (source Eq. 24).
      const Eigen::Matrix<double, 6, 1> sel = cutSelector(s_, cut);
      const Eigen::Matrix<double, 1, 6> krow = sel.transpose() * s_.ke(cut.element) * s_.transform(cut.element);
      const Eigen::Matrix<int, 6, 1> d = s_.nodeDofs(cut.element);
      for (int k = 0; k < 6; ++k) {
        if (d(k) >= 0) out_.map_q.row(row) += krow(k) * sh_.phi.row(d(k));
      }
      if (mu != 1.0) out_.map_q.row(row) *= mu;
      return;
    }

    // fs: equilibrium of the free body, moments about the cut point. With r its rigid
    // virtual motion, the generalized force of the other part on it is
    //   Q = Σ_{e∈E} r_eᵀ m_e (ü_e + g_e) + Σ_masses r_kᵀ M_k (ü_k + g) − Σ_gears r_k·F + Σ_N r_kᵀ (C u̇)_k.
    const FreeBodySets fb = freeBody(s_, cut, key);
    const double sign = cut.load == CutLoad::Shear || (at_b != (cut.free_body == FreeBody::NodeSide)) ? 1.0 : -1.0;
    const double f = sign * mu;
    Eigen::VectorXd z = Eigen::VectorXd::Zero(s_.dofs());  // Σ r_eᵀ m_e (global)
    double c = 0.0;
    for (int e = 0; e < s_.elements(); ++e) {
      if (!fb.element[e]) continue;
      const StickElement& el = s_.params().elements[e];
      const Eigen::Vector3d ra = virtualMotion(s_, cut, el.a), rb = virtualMotion(s_, cut, el.b);
      Eigen::Matrix<double, 6, 1> rg;
      rg << ra, rb;
      const Eigen::Matrix<double, 6, 1> rl = s_.transform(e) * rg;
      // Bending and torsion blocks apart (the bending block is the reference's 4×4).
      const Eigen::Matrix4d mb = s_.me(e).topLeftCorner<4, 4>();
      const Eigen::Vector4d rb4 = rl.head<4>();
      const Eigen::Vector4d mr = mb * rb4;
      const Eigen::Vector2d mt = s_.me(e).bottomRightCorner<2, 2>() * rl.tail<2>();
      Eigen::Matrix<double, 6, 1> ml;
      ml << mr, mt;
      const Eigen::Matrix<double, 6, 1> mg = s_.transform(e).transpose() * ml;
      const Eigen::Matrix<int, 6, 1> d = s_.nodeDofs(e);
      for (int k = 0; k < 6; ++k) {
        if (d(k) >= 0) z(d(k)) += mg(k);
      }
      const Eigen::Vector4d we = mb * Eigen::Vector4d(s_.params().gravity, 0.0, s_.params().gravity, 0.0);
      c += rb4.dot(we);
    }
    for (int i = 0; i < static_cast<int>(s_.params().masses.size()); ++i) {
      const LumpedMass& lm = s_.params().masses[i];
      if (!fb.node[lm.node]) continue;
      const Eigen::Vector3d r = virtualMotion(s_, cut, lm.node);
      const Eigen::Vector3d mr3 = s_.lumpedMatrix(i) * r;
      const Eigen::Matrix<int, 3, 1> d = s_.dofs3(lm.node);
      for (int k = 0; k < 3; ++k) {
        if (d(k) >= 0) z(d(k)) += mr3(k);
      }
      c += mr3(0) * s_.params().gravity;
    }
    Eigen::VectorXd rho = Eigen::VectorXd::Zero(s_.dofs());  // r at the free body's nodes
    for (int k = 0; k < s_.nodes(); ++k) {
      if (!fb.node[k]) continue;
      const Eigen::Vector3d r = virtualMotion(s_, cut, k);
      const Eigen::Matrix<int, 3, 1> d = s_.dofs3(k);
      for (int i = 0; i < 3; ++i) {
        if (d(i) >= 0) rho(d(i)) = r(i);
      }
    }
    out_.map_a.row(row) = z.transpose() * sh_.phi;
    // Modal damping forces C·u̇ = M Σ_j φ_j 2ζ_jω_j q̇_j at the free body's DOFs.
    const Eigen::RowVectorXd rm = s_.dense() ? Eigen::RowVectorXd(rho.transpose() * s_.M() * sh_.phi)
                                             : Eigen::RowVectorXd((s_.Msparse() * rho).transpose() * sh_.phi);
    out_.map_v.row(row) = rm.cwiseProduct((2.0 * m_.zeta.cwiseProduct(m_.omega)).transpose());
    out_.map_c(row) = c;
    for (size_t g = 0; g < gear_nodes.size(); ++g) {
      const int k = gear_nodes[g];
      if (fb.node[k]) out_.map_f(row, g) = -virtualMotion(s_, cut, k)(0) * (m_.gear_count[g] / s_.symmetryFactor());
    }
    if (f != 1.0) {
      out_.map_a.row(row) *= f;
      out_.map_v.row(row) *= f;
      out_.map_f.row(row) *= f;
      out_.map_c(row) *= f;
    }
  }

 private:
  const StickModel& s_;
  const ModeShapes& sh_;
  const ModalModel& m_;
  ModalModel& out_;
};

}  // namespace

ModalModel buildModalModel(const StickModel& s, const ModeShapes& sh, const ModelRequest& req) {
  const int n = static_cast<int>(sh.omega.size());
  const double sym = s.symmetryFactor();
  ModalModel m;
  m.kind = sh.kind;
  m.omega = sh.omega;
  m.gen_mass = sh.gen_mass;
  m.zeta.setZero(n);
  for (int j = 0; j < n; ++j) {
    if (m.kind[j] == ModeKind::Flexible) {
      m.zeta(j) = s.params().damping;
    } else {
      m.rigid.push_back(j);
    }
  }
  m.applied = sh.phi.transpose() * s.gravityLoad();
  if (sym != 1.0) m.applied *= sym;
  m.gravity = s.params().gravity;
  m.weight = sym * s.totalMass() * s.params().gravity;

  // Gear attachments: w rows; off the plane of a half-model a gear and its twin.
  const int ng = static_cast<int>(req.gear_nodes.size());
  m.gear_rows.resize(ng, n);
  for (int g = 0; g < ng; ++g) {
    const int k = req.gear_nodes[g];
    m.gear_rows.row(g) = sh.phi.row(s.dof(k, Dof::W));
    m.gear_count.push_back(s.params().symmetric && !s.onCentreline(k) ? 2.0 : 1.0);
  }

  // Channels: every cut with every recovery, then the points' quantities.
  int nc = static_cast<int>(req.cuts.size() * req.recovery.size());
  for (const PointParams& p : req.points) nc += static_cast<int>(p.quantities.size());
  m.map_q.setZero(nc, n);
  m.map_v.setZero(nc, n);
  m.map_a.setZero(nc, n);
  m.map_f.setZero(nc, ng);
  m.map_c.setZero(nc);
  MapBuilder b(s, sh, m, m);
  for (const CutParams& cut : req.cuts) {
    for (Recovery rec : req.recovery) b.addCut(cut, rec, req.gear_nodes, "cut." + cut.name);
  }
  for (const PointParams& p : req.points) {
    const Eigen::RowVectorXd r = b.pointRow(p.node, p.dx, p.dy);
    for (PointQuantity q : p.quantities) {
      const int row = b.addRow(p.name + "." + pointQuantityName(q), pointQuantityUnit(q));
      if (q == PointQuantity::Displacement) m.map_q.row(row) = r;
      if (q == PointQuantity::Acceleration) m.map_a.row(row) = r;
      if (q == PointQuantity::AccelerationG) m.map_a.row(row) = r / s.params().gravity;
    }
  }
  return m;
}

}  // namespace taxidyn::structure

namespace taxidyn::structure {

double exactCutLoad(const StickModel& s, const CutParams& cut, const Eigen::VectorXd& u, const Eigen::VectorXd& udd) {
  const Eigen::Matrix<int, 6, 1> d = s.nodeDofs(cut.element);
  Eigen::Matrix<double, 6, 1> ug, ag;
  for (int k = 0; k < 6; ++k) {
    ug(k) = d(k) >= 0 ? u(d(k)) : 0.0;
    ag(k) = d(k) >= 0 ? udd(d(k)) : 0.0;
  }
  const auto& t = s.transform(cut.element);
  const Eigen::Matrix<double, 6, 1> f =
      s.ke(cut.element) * (t * ug) + s.me(cut.element) * (t * ag) + s.elementWeight(cut.element);
  const double mu = s.onCentreline(s.params().elements[cut.element]) ? 2.0 : 1.0;
  return mu * cutSelector(s, cut).dot(f);
}

}  // namespace taxidyn::structure
