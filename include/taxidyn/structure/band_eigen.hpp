#pragma once
// The generalized symmetric eigenproblem K·φ = λ·M·φ of band matrices (issue 16): a
// beam's or a chain-like stick model's matrices in node order have a few diagonals, and
// their eigenpairs cost O(n·kd²) each instead of a dense O(n³) for all of them.
//
// The method, per eigenvalue in ascending order: Sylvester's law of inertia (the number
// of negative pivots of the LDLᵀ of K − σM is the number of eigenvalues below σ, M
// positive definite) brackets it by bisection until the bracket holds it alone; then
// Rayleigh-quotient inverse iteration, kept inside the bracket, converges on its
// vector (the LDLᵀ's solves, or the banded LU's with partial pivoting where those do not
// converge). Near λ the solves' round-off (~ε·‖K‖ in each entry) leaves the vector an
// error of ~ε·λ_max / the gap to its neighbours and σ + 1/ν one of ~ε·λ_max, as in a
// dense solver (on the 600-element beam λ_max/λ_1 ~ 1e12); so one step of refinement
// follows, x ← x − (K − σ'M)⁻¹r with the residual r = Kx − λMx summed in long double and
// σ' = λ(1 − 1e-6), and the eigenvalue is the vector's Rayleigh quotient, also in long
// double. Eigenvalues within 1e-10 (relative) of each other (a symmetric structure's
// twin modes, a fine mesh's top) are solved together, their vectors any M-orthonormal
// basis of their space. On the beams of 12 and 120 elements and the stick models every
// mode is the long-double dense solver's to 2e-11 (tests/run/sparse_modes_test.cpp).
// The lowest modes of a stiff model are still better from a shift-invert solver whose
// shift stays away from them (the caller's split, modal_model.cpp).
#include <Eigen/Dense>
#include <vector>

namespace taxidyn::structure {

// A symmetric band matrix: A(i, j) = 0 for |i − j| > kd; the lower band is stored.
class SymBand {
 public:
  SymBand() = default;
  SymBand(int n, int kd) : n_(n), kd_(kd), a_(static_cast<size_t>(n) * (kd + 1), 0.0) {}
  int n() const { return n_; }
  int kd() const { return kd_; }
  // Entry (i, j) with i ≥ j, i − j ≤ kd.
  double& at(int i, int j) { return a_[static_cast<size_t>(j) * (kd_ + 1) + (i - j)]; }
  double at(int i, int j) const { return a_[static_cast<size_t>(j) * (kd_ + 1) + (i - j)]; }
  // y = A·x.
  void multiply(const double* x, double* y) const;

 private:
  int n_ = 0, kd_ = 0;
  std::vector<double> a_;
};

struct BandEigenpairs {
  Eigen::VectorXd lambda;   // ascending
  Eigen::MatrixXd vectors;  // n × count, M-orthonormal (φᵀMφ = 1)
  long factorizations = 0;  // LDLᵀ counts and LU factorizations done (a cost figure)
};

// The eigenpairs of index skip … skip + count − 1 (0-based, ascending, counting every
// eigenvalue, e.g. skip = the rigid-body modes at λ ≈ 0) of K·φ = λ·M·φ; K symmetric
// positive semi-definite and M positive definite, of the same size and bandwidth.
// lower: an eigenvalue bound with exactly `skip` eigenvalues below it (the first wanted
// one lies above it). Throws std::runtime_error if an eigenvalue cannot be isolated or
// the iteration does not converge.
BandEigenpairs bandEigenpairs(const SymBand& K, const SymBand& M, int skip, int count, double lower);
// The same, with the vectors written into `vectors` (n × count; e.g. columns of the
// caller's mode matrix, so that no second n × count copy is made); the result's vectors
// are left empty.
BandEigenpairs bandEigenpairs(const SymBand& K, const SymBand& M, int skip, int count, double lower,
                              Eigen::Ref<Eigen::MatrixXd> vectors);

// The number of eigenvalues of K·φ = λ·M·φ below σ (the inertia of K − σM).
int eigenvaluesBelow(const SymBand& K, const SymBand& M, double sigma);

// A bound above every eigenvalue (within a factor 4 of the largest), searched upward from
// `from` > 0 by the eigenvalue counts.
double spectrumTop(const SymBand& K, const SymBand& M, double from);

// The lowest eigenvalue of K·φ = λ·M·φ on the M-orthogonal complement of the columns of
// `rigid` (e.g. the rigid-body modes), by inverse iteration with the shift σ < 0 (K − σM
// is then definite); to about 1e-12 relative, or 0 when it is not above round-off.
double lowestAbove(const SymBand& K, const SymBand& M, const Eigen::MatrixXd& rigid, double sigma);

}  // namespace taxidyn::structure
