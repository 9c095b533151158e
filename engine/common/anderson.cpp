#include "taxidyn/common/anderson.hpp"

#include <cmath>
#include <stdexcept>
#include <algorithm>

namespace taxidyn {

Anderson::Anderson(int capacity, int depth) : cap_(capacity), depth_(depth) {
  if (capacity < 1 || depth < 1) throw std::invalid_argument("Anderson: capacity and depth must be at least 1");
  w_.assign(cap_, 1.0);
  const size_t slots = static_cast<size_t>(depth_ + 1) * cap_;
  f_.assign(slots, 0.0);
  g_.assign(slots, 0.0);
  q_.assign(static_cast<size_t>(depth_) * cap_, 0.0);
  r_.assign(static_cast<size_t>(depth_) * depth_, 0.0);
  gamma_.assign(depth_, 0.0);
  rhs_.assign(depth_, 0.0);
  used_.assign(depth_, 0);
}

void Anderson::reset(int n, const double* w) {
  if (n < 1 || n > cap_) throw std::invalid_argument("Anderson::reset: n must be 1 … capacity");
  for (int i = 0; i < n; ++i) {
    if (!(w[i] > 0) || !std::isfinite(w[i])) throw std::invalid_argument("Anderson::reset: weights must be positive and finite");
    w_[i] = w[i];
  }
  n_ = n;
  k_ = 0;
}

void Anderson::step(const double* x, const double* g, double* next) {
  const int n = n_;
  const long k = k_;
  double* fk = fSlot(k);
  double* gk = gSlot(k);
  for (int i = 0; i < n; ++i) {
    fk[i] = w_[i] * (g[i] - x[i]);
    gk[i] = g[i];
  }
  ++k_;
  const int m = static_cast<int>(std::min<long>(k, depth_));
  if (m == 0) {
    for (int i = 0; i < n; ++i) next[i] = gk[i];
    return;
  }
  // ΔF's columns newest first: column c = f_{k−c} − f_{k−c−1}, orthogonalized against
  // the kept ones (modified Gram–Schmidt); kept when what is left of it is more than
  // 1e-8 of its norm.
  int kept = 0;
  for (int c = 0; c < m; ++c) {
    const double* fa = fSlot(k - c);
    const double* fb = fSlot(k - c - 1);
    double* qc = q_.data() + static_cast<size_t>(kept) * n;
    double norm0 = 0.0;
    for (int i = 0; i < n; ++i) {
      qc[i] = fa[i] - fb[i];
      norm0 += qc[i] * qc[i];
    }
    norm0 = std::sqrt(norm0);
    if (!(norm0 > 0.0) || !std::isfinite(norm0)) continue;
    for (int p = 0; p < kept; ++p) {
      const double* qp = q_.data() + static_cast<size_t>(p) * n;
      double d = 0.0;
      for (int i = 0; i < n; ++i) d += qp[i] * qc[i];
      r_[static_cast<size_t>(p) * depth_ + kept] = d;
      for (int i = 0; i < n; ++i) qc[i] -= d * qp[i];
    }
    double norm = 0.0;
    for (int i = 0; i < n; ++i) norm += qc[i] * qc[i];
    norm = std::sqrt(norm);
    if (!(norm > 1e-8 * norm0)) continue;
    for (int i = 0; i < n; ++i) qc[i] /= norm;
    r_[static_cast<size_t>(kept) * depth_ + kept] = norm;
    used_[kept] = c;
    ++kept;
  }
  // γ = R⁻¹Qᵀf_k; x_{k+1} = g_k − Σ_c γ_c (g_{k−c} − g_{k−c−1}).
  for (int p = 0; p < kept; ++p) {
    const double* qp = q_.data() + static_cast<size_t>(p) * n;
    double d = 0.0;
    for (int i = 0; i < n; ++i) d += qp[i] * fk[i];
    rhs_[p] = d;
  }
  for (int p = kept - 1; p >= 0; --p) {
    double v = rhs_[p];
    for (int s = p + 1; s < kept; ++s) v -= r_[static_cast<size_t>(p) * depth_ + s] * gamma_[s];
    gamma_[p] = v / r_[static_cast<size_t>(p) * depth_ + p];
  }
  for (int i = 0; i < n; ++i) next[i] = gk[i];
  for (int p = 0; p < kept; ++p) {
    const int c = used_[p];
    const double* ga = gSlot(k - c);
    const double* gb = gSlot(k - c - 1);
    const double gp = gamma_[p];
    for (int i = 0; i < n; ++i) next[i] -= gp * (ga[i] - gb[i]);
  }
}

}  // namespace taxidyn
