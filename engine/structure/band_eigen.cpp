#include "taxidyn/structure/band_eigen.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace taxidyn::structure {

void SymBand::multiply(const double* x, double* y) const {
  for (int i = 0; i < n_; ++i) y[i] = at(i, i) * x[i];
  for (int j = 0; j < n_; ++j) {
    const int last = std::min(n_ - 1, j + kd_);
    for (int i = j + 1; i <= last; ++i) {
      const double a = at(i, j);
      y[i] += a * x[j];
      y[j] += a * x[i];
    }
  }
}

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
// Eigenvalues closer than this (relative) are one cluster: solved together, their
// vectors any M-orthonormal basis of the cluster's space.
constexpr double kCluster = 1e-10;

// Factorizations of A = K − σM, their storage made once.
class Shifted {
 public:
  Shifted(const SymBand& K, const SymBand& M)
      : K_(K), M_(M), n_(K.n()), kd_(K.kd()), ld_(3 * kd_ + 1),
        l_(static_cast<size_t>(n_) * (kd_ + 1)), d_(n_), dinv_(n_), lu_(static_cast<size_t>(n_) * ld_), piv_(n_) {
    // The scale of A's entries, for a pivot that is zero to round-off.
    for (int j = 0; j < n_; ++j) scale_ = std::max({scale_, std::abs(K.at(j, j)), std::abs(M.at(j, j))});
  }
  long factorizations = 0;

  // The number of negative pivots of A's LDLᵀ (no pivoting: the inertia of A).
  int negatives(double sigma) {
    ++factorizations;
    int neg = 0;
    const int w = kd_ + 1;
    for (int j = 0; j < n_; ++j) {
      // Column j of L·D (row offsets 0 … kd below the diagonal) from A's column j.
      const int last = std::min(n_ - 1, j + kd_);
      double* col = &l_[static_cast<size_t>(j) * w];
      for (int i = j; i <= last; ++i) col[i - j] = K_.at(i, j) - sigma * M_.at(i, j);
      for (int k = std::max(0, j - kd_); k < j; ++k) {
        const double* ck = &l_[static_cast<size_t>(k) * w];  // L(·, k)·d_k in ck, L(j,k) = ck[j-k]/d_k
        const double ljk = ck[j - k] * dinv_[k];
        const int lk = std::min(last, k + kd_);
        for (int i = j; i <= lk; ++i) col[i - j] -= ljk * ck[i - k];
      }
      double dj = col[0];
      if (dj == 0.0) dj = kEps * scale_;
      d_[j] = dj;
      dinv_[j] = 1.0 / dj;
      if (dj < 0) ++neg;
    }
    return neg;
  }

  // x ← A⁻¹x with the last negatives() (its LDLᵀ).
  void solveLdl(double* x) const {
    const int w = kd_ + 1;
    for (int k = 0; k < n_; ++k) {
      const double* ck = &l_[static_cast<size_t>(k) * w];
      const double xk = x[k] * dinv_[k];
      const int last = std::min(n_ - 1, k + kd_);
      for (int i = k + 1; i <= last; ++i) x[i] -= ck[i - k] * xk;
    }
    // Lᵀ by columns of L from the last (each x[i], once final, updates the kd entries
    // above it): the chain from one entry to the next is one product, not kd.
    for (int i = n_ - 1; i >= 0; --i) {
      const double xi = x[i] *= dinv_[i];
      for (int k = std::max(0, i - kd_); k < i; ++k) x[k] -= l_[static_cast<size_t>(k) * w + (i - k)] * xi;
    }
  }

  // LU with partial pivoting of A (LAPACK's band layout: A(i, j) at row kl + ku + i − j
  // of column j, kl = ku = kd, rows for the fill above).
  void factor(double sigma) {
    ++factorizations;
    const int kl = kd_;
    for (int j = 0; j < n_; ++j) {
      double* c = &lu_[static_cast<size_t>(j) * ld_];
      std::fill(c, c + kd_, 0.0);  // the rows of the fill above the band
      for (int r = kd_; r < ld_; ++r) {
        const int i = j + r - 2 * kd_;  // A(i, j) at row 2kd + i − j
        if (i < 0 || i >= n_) {
          c[r] = 0.0;
        } else {
          c[r] = i >= j ? K_.at(i, j) - sigma * M_.at(i, j) : K_.at(j, i) - sigma * M_.at(j, i);
        }
      }
    }
    int ju = 0;
    for (int j = 0; j < n_; ++j) {
      const int km = std::min(kl, n_ - 1 - j);
      int p = j;
      for (int i = j + 1; i <= j + km; ++i) {
        if (std::abs(a(i, j)) > std::abs(a(p, j))) p = i;
      }
      piv_[j] = p;
      if (a(p, j) == 0.0) a(p, j) = kEps * scale_;  // singular to round-off: σ is an eigenvalue
      ju = std::max(ju, std::min(p + kd_, n_ - 1));
      if (p != j) {
        for (int c = j; c <= ju; ++c) std::swap(a(p, c), a(j, c));
      }
      const double inv = 1.0 / a(j, j);
      for (int i = j + 1; i <= j + km; ++i) a(i, j) *= inv;
      for (int c = j + 1; c <= ju; ++c) {
        const double u = a(j, c);
        if (u == 0.0) continue;
        for (int i = j + 1; i <= j + km; ++i) a(i, c) -= a(i, j) * u;
      }
    }
  }

  // x ← A⁻¹x with the last factor().
  void solve(double* x) const {
    const int kl = kd_, kv = 2 * kd_;
    for (int j = 0; j < n_; ++j) {
      const int km = std::min(kl, n_ - 1 - j);
      if (piv_[j] != j) std::swap(x[j], x[piv_[j]]);
      for (int i = j + 1; i <= j + km; ++i) x[i] -= a(i, j) * x[j];
    }
    for (int j = n_ - 1; j >= 0; --j) {
      x[j] /= a(j, j);
      for (int i = std::max(0, j - kv); i < j; ++i) x[i] -= a(i, j) * x[j];
    }
  }

 private:
  double& a(int i, int j) { return lu_[static_cast<size_t>(j) * ld_ + (2 * kd_ + i - j)]; }
  double a(int i, int j) const { return lu_[static_cast<size_t>(j) * ld_ + (2 * kd_ + i - j)]; }

  const SymBand& K_;
  const SymBand& M_;
  int n_, kd_, ld_;
  double scale_ = 0;
  std::vector<double> l_, d_, dinv_, lu_;
  std::vector<int> piv_;
};

// Bisection point of a bracket: geometric for a positive one (the spectrum of a stiff
// model spans many decades), else the midpoint.
double split(double a, double b) { return a > 0 ? std::sqrt(a) * std::sqrt(b) : 0.5 * (a + b); }

// The eigenvalue counts sampled so far: σ → the number of eigenvalues below σ.
class Counts {
 public:
  Counts(Shifted& f) : f_(f) {}
  int at(double sigma) {
    const auto it = c_.find(sigma);
    if (it != c_.end()) return it->second;
    const int c = f_.negatives(sigma);
    c_.emplace(sigma, c);
    return c;
  }
  void set(double sigma, int c) { c_[sigma] = c; }
  // Forget the samples below the last one with count ≤ j (eigenvalues up to j solved:
  // the later brackets need none of them).
  void solvedUpTo(int j) {
    auto it = c_.begin();
    while (it != c_.end() && std::next(it) != c_.end() && std::next(it)->second <= j) it = c_.erase(it);
  }
  // The tightest sampled bracket of eigenvalue j: count(a) ≤ j < count(b).
  void bracket(int j, double& a, int& ca, double& b, int& cb) const {
    a = -std::numeric_limits<double>::infinity();
    b = std::numeric_limits<double>::infinity();
    ca = 0;
    cb = std::numeric_limits<int>::max();
    for (const auto& [s, c] : c_) {
      if (c <= j) {
        a = s, ca = c;
      } else {
        b = s, cb = c;
        break;
      }
    }
  }

 private:
  Shifted& f_;
  std::map<double, int> c_;
};

// M-inner product and the M-orthogonalization of x against columns 0 … k − 1 of V
// (twice: classical Gram–Schmidt loses orthogonality once).
double mdot(const SymBand& M, const Eigen::VectorXd& x, const Eigen::VectorXd& y, Eigen::VectorXd& work) {
  M.multiply(y.data(), work.data());
  return x.dot(work);
}

void orthogonalize(const SymBand& M, const Eigen::Ref<const Eigen::MatrixXd>& V, int first, int k, Eigen::VectorXd& x,
                   Eigen::VectorXd& work) {
  if (k == 0) return;
  for (int pass = 0; pass < 2; ++pass) {
    M.multiply(x.data(), work.data());
    for (int c = first; c < first + k; ++c) x -= V.col(c).dot(work) * V.col(c);
  }
}

// xᵀ·A·x summed in long double.
long double quadratic(const SymBand& A, const Eigen::VectorXd& x) {
  long double diag = 0, off = 0;
  for (int j = 0; j < A.n(); ++j) {
    diag += static_cast<long double>(A.at(j, j)) * x(j) * x(j);
    const int last = std::min(A.n() - 1, j + A.kd());
    for (int i = j + 1; i <= last; ++i) off += static_cast<long double>(A.at(i, j)) * x(i) * x(j);
  }
  return diag + 2 * off;
}

// r = K·x − λ·M·x summed in long double, rounded.
void residual(const SymBand& K, const SymBand& M, const Eigen::VectorXd& x, long double lambda, Eigen::VectorXd& r) {
  const int n = K.n();
  for (int i = 0; i < n; ++i) {
    long double sum = 0;
    for (int j = std::max(0, i - K.kd()); j <= std::min(n - 1, i + K.kd()); ++j) {
      const double k = i >= j ? K.at(i, j) : K.at(j, i), m = i >= j ? M.at(i, j) : M.at(j, i);
      sum += (static_cast<long double>(k) - lambda * m) * x(j);
    }
    r(i) = static_cast<double>(sum);
  }
}

// A deterministic start vector with content in every mode (the i-th of several): the
// entries pseudo-random in [−1, 1) (splitmix64 of i and the row), so that no wavenumber
// is preferred and an eigenvalue's vector is reached in the fewest solves.
Eigen::VectorXd start(int n, int i) {
  Eigen::VectorXd x(n);
  for (int r = 0; r < n; ++r) {
    uint64_t z = (static_cast<uint64_t>(i) << 32) + static_cast<uint64_t>(r) + 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    x(r) = static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;
  }
  return x;
}

}  // namespace

int eigenvaluesBelow(const SymBand& K, const SymBand& M, double sigma) {
  Shifted f(K, M);
  return f.negatives(sigma);
}

double spectrumTop(const SymBand& K, const SymBand& M, double from) {
  Shifted f(K, M);
  double top = std::max(from, std::numeric_limits<double>::min());
  for (int k = 0; f.negatives(top) < K.n(); ++k) {
    if (k > 2000) throw std::runtime_error("spectrumTop: no upper bound of the spectrum");
    top *= 4.0;
  }
  return top;
}

double lowestAbove(const SymBand& K, const SymBand& M, const Eigen::MatrixXd& rigid, double sigma) {
  const int n = K.n();
  Shifted f(K, M);
  f.factor(sigma);
  // The rigid columns M-orthonormalized, to project them out of every iterate.
  Eigen::MatrixXd R = rigid;
  Eigen::VectorXd x(n), y(n), work(n);
  for (int c = 0; c < R.cols(); ++c) {
    x = R.col(c);
    orthogonalize(M, R, 0, c, x, work);
    R.col(c) = x / std::sqrt(mdot(M, x, x, work));
  }
  x = start(n, 0);
  orthogonalize(M, R, 0, static_cast<int>(R.cols()), x, work);
  x /= std::sqrt(mdot(M, x, x, work));
  double lambda = 0, last = std::numeric_limits<double>::infinity();
  for (int it = 0; it < 500; ++it) {
    M.multiply(x.data(), y.data());
    const Eigen::VectorXd mx = y;
    f.solve(y.data());
    orthogonalize(M, R, 0, static_cast<int>(R.cols()), y, work);
    const double nu = mx.dot(y);
    if (!(nu > 0)) return 0.0;
    lambda = sigma + 1.0 / nu;
    y /= std::sqrt(mdot(M, y, y, work));
    x = y;
    if (std::abs(lambda - last) <= 1e-13 * std::abs(lambda)) break;
    last = lambda;
  }
  return lambda;
}

BandEigenpairs bandEigenpairs(const SymBand& K, const SymBand& M, int skip, int count, double lower) {
  BandEigenpairs out;
  out.vectors.setZero(K.n(), count);
  const BandEigenpairs e = bandEigenpairs(K, M, skip, count, lower, out.vectors);
  out.lambda = e.lambda;
  out.factorizations = e.factorizations;
  return out;
}

BandEigenpairs bandEigenpairs(const SymBand& K, const SymBand& M, int skip, int count, double lower,
                              Eigen::Ref<Eigen::MatrixXd> vectors) {
  const int n = K.n();
  if (M.n() != n || M.kd() != K.kd() || skip < 0 || count < 0 || skip + count > n || vectors.rows() != n ||
      vectors.cols() != count)
    throw std::invalid_argument("bandEigenpairs: sizes do not match");
  Shifted f(K, M);
  Counts counts(f);
  BandEigenpairs out;
  out.lambda.setZero(count);
  if (count == 0) return out;
  if (counts.at(lower) != skip)
    throw std::runtime_error("bandEigenpairs: " + std::to_string(counts.at(lower)) +
                             " eigenvalues lie below the lower bound, expected " + std::to_string(skip));
  // An upper bound above the last wanted eigenvalue.
  double upper = std::max(4.0 * std::abs(lower), 1.0);
  for (int k = 0; counts.at(upper) < skip + count; ++k) {
    if (k > 2000) throw std::runtime_error("bandEigenpairs: no upper bound of the spectrum");
    upper *= 4.0;
  }
  Eigen::VectorXd x(n), y(n), mx(n), work(n);
  for (int j = skip; j < skip + count;) {
    // Bisect until eigenvalue j is alone in its bracket, or the bracket is at round-off.
    double a, b;
    int ca, cb;
    counts.bracket(j, a, ca, b, cb);
    // The next eigenvalue guessed from the last two (a smooth spectrum's next ratio r):
    // counts at λ·√r and λ·r^1.5 usually isolate it at once, and λ·r starts the iteration.
    double guess = 0;
    if (const int c = j - skip; c >= 2) {
      const double last = out.lambda(c - 1), r = last / out.lambda(c - 2);
      if (r > 1 && std::isfinite(r)) {
        guess = last * r;
        // From three: the ratios' trend too (log λ extrapolated quadratically), if the
        // spectrum's ratios shrink smoothly there.
        if (c >= 3) {
          const double r0 = out.lambda(c - 2) / out.lambda(c - 3);
          if (r0 > 1 && r < r0 && std::isfinite(r0)) guess = last * r * (r / r0);
        }
        for (double t : {last * std::sqrt(r), guess * std::sqrt(r)}) {
          if (!(t > a && t < b) || cb - ca <= 1) continue;
          const int ct = counts.at(t);
          if (ct <= j) {
            a = t, ca = ct;
          } else {
            b = t, cb = ct;
          }
        }
      }
    }
    while (cb - ca > 1 && b - a > kCluster * std::max(std::abs(a), std::abs(b))) {
      const double m = split(a, b);
      if (counts.at(m) <= j) {
        a = m, ca = counts.at(m);
      } else {
        b = m, cb = counts.at(m);
      }
    }
    const int col = j - skip;
    if (cb - ca > 1) {
      // Eigenvalues ca … cb − 1 within kCluster: subspace iteration at the bracket's
      // middle, then Rayleigh–Ritz on the subspace.
      const int k = std::min(cb - ca, skip + count - ca);
      const int first = ca - skip;  // the cluster's first column (≤ col)
      const double sigma = 0.5 * (a + b);
      f.factor(sigma);
      int near = std::max(first, 0);
      while (near > 0 && out.lambda(near - 1) >= a - 1e-3 * std::abs(a)) --near;
      Eigen::MatrixXd V = vectors.middleCols(near, std::max(first, 0) - near);
      Eigen::MatrixXd Y(n, cb - ca);
      for (int i = 0; i < cb - ca; ++i) Y.col(i) = start(n, ca + i);
      for (int it = 0; it < 4; ++it) {
        for (int i = 0; i < Y.cols(); ++i) {
          x = Y.col(i);
          M.multiply(x.data(), y.data());
          f.solve(y.data());
          Eigen::MatrixXd Vy(n, V.cols() + i);
          Vy << V, Y.leftCols(i);
          orthogonalize(M, Vy, 0, static_cast<int>(Vy.cols()), y, work);
          y /= std::sqrt(mdot(M, y, y, work));
          Y.col(i) = y;
        }
      }
      Eigen::MatrixXd KY(n, Y.cols()), MY(n, Y.cols());
      for (int i = 0; i < Y.cols(); ++i) {
        K.multiply(Y.col(i).data(), KY.col(i).data());
        M.multiply(Y.col(i).data(), MY.col(i).data());
      }
      Eigen::MatrixXd kr = Y.transpose() * KY, mr = Y.transpose() * MY;
      kr = 0.5 * (kr + kr.transpose()).eval();
      mr = 0.5 * (mr + mr.transpose()).eval();
      Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(kr, mr);
      const Eigen::MatrixXd R = Y * es.eigenvectors();
      for (int i = 0; i < k; ++i) {
        if (first + i < col) continue;  // solved before (the cluster's start was below skip)
        out.lambda(first + i) = es.eigenvalues()(i);
        vectors.col(first + i) = R.col(i);
      }
      j = ca + k;
      counts.solvedUpTo(j - 1);
      continue;
    }
    // Rayleigh-quotient inverse iteration inside the bracket (a, b), M-orthogonal to the
    // vectors of eigenvalues within 1e-3 (relative) below it: distinct eigenvalues'
    // vectors are orthogonal by themselves to the accuracy of each, close ones are kept
    // so.
    // The solves by the LDLᵀ that counts (cheaper, and each gives a count), or, if that
    // does not converge (no pivoting: a pivot near zero can spoil it), by the LU.
    int near = col;
    while (near > 0 && out.lambda(near - 1) >= a - 1e-3 * std::abs(a)) --near;
    const double a0 = a, b0 = b;
    double lambda = 0;
    bool done = false;
    for (int pass = 0; pass < 2 && !done; ++pass) {
      const bool ldl = pass == 0;
      a = a0, b = b0;
      x = start(n, j);
      orthogonalize(M, vectors, near, col - near, x, work);
      const double xmx = mdot(M, x, x, work);  // work = Mx
      x /= std::sqrt(xmx);
      mx = work / std::sqrt(xmx);
      double sigma = guess > a && guess < b ? guess : split(a, b), last_step = std::numeric_limits<double>::infinity();
      lambda = sigma;
      for (int it = 0; it < 60 && !done; ++it) {
        if (ldl) {
          counts.set(sigma, f.negatives(sigma));  // the count comes with it
        } else {
          f.factor(sigma);
        }
        y = mx;  // M·x (kept from the last product with the iterate)
        if (ldl) {
          f.solveLdl(y.data());
        } else {
          f.solve(y.data());
        }
        const double nu = mx.dot(y);  // xᵀM(K − σM)⁻¹Mx, x M-normalized
        // The next shift: y's Rayleigh quotient, σ + yᵀ(K − σM)y / yᵀMy = σ + ν / yᵀMy
        // (its error the square of y's; σ + 1/ν, x's, is far off while x is).
        const double ymy = mdot(M, y, y, work);
        const double step = nu / ymy;
        lambda = sigma + step;
        // y normalized; work = M·y before it (mdot's product), so the next M·x is at hand.
        double norm = std::sqrt(ymy);
        if (col > near) {
          orthogonalize(M, vectors, near, col - near, y, work);
          norm = std::sqrt(mdot(M, y, y, work));
        }
        if (nu < 0) norm = -norm;  // keep the direction (for the change test)
        y /= norm;
        mx = work / norm;
        const double change = (y - x).cwiseAbs().maxCoeff() / y.cwiseAbs().maxCoeff();
        x = y;
        // Converged once the vector moves by c ≤ 1e-5 and either the shift's correction
        // is at 1e-10 of λ (the iteration is in its cubic regime: the step leaves an
        // error ~c³) or it has stopped shrinking (RQI otherwise shrinks it cubically):
        // the vector is at its round-off floor, ~ε·λ_max/λ, which for the lower modes of
        // a fine mesh is far above 1e-10 and which more passes do not lower. The
        // refinement below removes that floor, and the eigenvalue is taken from the
        // vector.
        if (change <= 1e-5 &&
            (std::abs(step) <= 1e-10 * std::abs(lambda) || std::abs(step) >= 0.25 * std::abs(last_step)))
          done = true;
        last_step = step;
        if (lambda > a && lambda < b) {
          sigma = lambda;
        } else {
          // Left the bracket (it was heading for a neighbour): halve it and restart there.
          done = false;
          const double m = split(a, b);
          if (counts.at(m) <= j) {
            a = m;
          } else {
            b = m;
          }
          sigma = split(a, b);
          last_step = std::numeric_limits<double>::infinity();
          if (b - a <= kCluster * std::abs(b)) {
            // A neighbour within the cluster width, which the iteration cannot tell from
            // this one: the eigenvalue is the bracket's to kCluster, the vector in their
            // span (and M-orthogonal to the neighbour's, which is solved after it).
            lambda = sigma;
            done = true;
          }
        }
      }
    }
    if (!done)
      throw std::runtime_error("bandEigenpairs: the inverse iteration for eigenvalue " + std::to_string(j) +
                               " did not converge");
    // The eigenvalue as the Rayleigh quotient of the vector (its error is the square of
    // the vector's), summed in long double: the shift σ + ν / yᵀMy carries the round-off
    // of the solve near singularity (~ε·λ_max), the quotient does not. The vector
    // carries it too (~ε·λ_max / the gap to its neighbours): one step of refinement with
    // the residual r = Kx − λMx in long double, x ← x − (K − σM)⁻¹r with σ a little below
    // λ (the neighbours' components then come out right to 1e-6·λ / the gap), removes
    // it. The solve by the LDLᵀ (σ is as far from λ as the iteration's last shifts were),
    // or by the LU if its correction is not small (a pivot near zero).
    residual(K, M, x, quadratic(K, x) / quadratic(M, x), mx);
    const double sigma_r = lambda * (1 - 1e-6);
    y = mx;
    counts.set(sigma_r, f.negatives(sigma_r));
    f.solveLdl(y.data());
    if (!(y.cwiseAbs().maxCoeff() <= 1e-6 * x.cwiseAbs().maxCoeff())) {
      y = mx;
      f.factor(sigma_r);
      f.solve(y.data());
    }
    x -= y;
    orthogonalize(M, vectors, near, col - near, x, work);
    x /= std::sqrt(mdot(M, x, x, work));
    lambda = static_cast<double>(quadratic(K, x) / quadratic(M, x));
    out.lambda(col) = lambda;
    vectors.col(col) = x;
    counts.solvedUpTo(j);
    ++j;
  }
  out.factorizations = f.factorizations;
  return out;
}

}  // namespace taxidyn::structure
