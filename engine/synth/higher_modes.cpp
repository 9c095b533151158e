#include "taxidyn/synth/higher_modes.hpp"

#include "taxidyn/common/extrapolation.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "taxidyn/common/hermite.hpp"
#include "taxidyn/common/vecmath.hpp"

namespace taxidyn::synth {

namespace {
void stepKernel(int m, const double* const* c, const double* __restrict f0, const double* __restrict f1,
                const double* __restrict xs, double* __restrict o);
// The exact modes up to the sample grid's Nyquist frequency (ω·dt ≤ π, the default
// quasi-static cutoff) in the series: no exp or sincos per mode at an evaluation.
constexpr double kSeriesUpTo = 3.1415926535897932 * (1.0 + 1e-12);
// The exact response's polynomial (see BetweenSamples): up to ω·dt = π, with at most
// this many derivatives a side.
constexpr double kPolynomialUpTo = kSeriesUpTo;
constexpr int kMostPolynomialOrder = 12;

// The least P ≥ 2 for which the interpolant's error bound, (θ_j/2)^(2P+2)/(2P+2)! of mode
// j's free amplitude (θ_j = ω_j·dt), summed over the modes weighted by their static
// displacements at the attachments per unit input, is within kPolynomialError of those
// displacements' sum; 0 if a mode is above kPolynomialUpTo or no P up to
// kMostPolynomialOrder will do. A rigid mode's response under a linear force is a
// cubic: exact at any P ≥ 2.
int polynomialOrderFor(const Eigen::VectorXd& omega, const Eigen::VectorXd& mass, const Eigen::MatrixXd& part,
                       const Eigen::MatrixXd& rows, double dt) {
  const Eigen::Index m = omega.size();
  if (m == 0) return 0;
  std::vector<double> weight(static_cast<size_t>(m), 0.0);
  double total = 0.0;
  for (Eigen::Index j = 0; j < m; ++j) {
    if (!(omega(j) * dt <= kPolynomialUpTo)) return 0;
    if (omega(j) == 0) continue;
    weight[j] = rows.col(j).cwiseAbs().sum() * part.row(j).cwiseAbs().sum() / (mass(j) * omega(j) * omega(j));
    total += weight[j];
  }
  if (!(total > 0)) return 2;
  for (int p = 2; p <= kMostPolynomialOrder; ++p) {
    double err = 0.0;
    for (Eigen::Index j = 0; j < m; ++j) {
      double bound = weight[j];
      for (int i = 1; i <= 2 * p + 2; ++i) bound *= 0.5 * omega(j) * dt / i;
      err += bound;
    }
    if (err <= HigherModes::kPolynomialError * total) return p;
  }
  return 0;
}

// o[l] += h[l]·u, l < n: an input's impulse response added (built for AVX-512, AVX2 and
// the baseline: without FMA contraction, the same bits).
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
void axpyKernel(int n, const double* __restrict h, double u, double* __restrict o) {
  for (int l = 0; l < n; ++l) o[l] += h[l] * u;
}

// o[l] += st[l]·u + rp[l]·s + qd[l]·c, l < n: a parabola's step, ramp and quad responses.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
void parabolaKernel(int n, const double* __restrict st, const double* __restrict rp, const double* __restrict qd,
                    double u, double s, double c, double* __restrict o) {
  for (int l = 0; l < n; ++l) o[l] += st[l] * u + rp[l] * s + qd[l] * c;
}


// Σ_j c_j·q_j and Σ_j c_j·q̇_j over m modes of a state (q_j at [2j], q̇_j at [2j + 1])
// with c2 = the coefficients twice each (c_j at [2j] and [2j + 1]): four partial sums
// each (a thousand modes' sum is otherwise one chain of additions), mode j in sum j mod 4,
// as eight lanes over the interleaved state. For `count` coefficient arrays (array p at
// c2 + p·2m) and `rows` states (state r at xs + r·2m) into w[p·rows + r], wd[p·rows + r],
// each array read once for four states; every sum in the same order whatever the rows
// (the same bits), and on every instruction set.
typedef double V8 __attribute__((vector_size(64)));  // elementwise, any instruction set
template <int Q>
[[gnu::always_inline]] inline void projectRows(int m, const double* __restrict c2, const double* __restrict xs,
                                               double* w, double* wd) {
  const std::ptrdiff_t n2 = 2 * static_cast<std::ptrdiff_t>(m);
  V8 s[Q];
  for (int q = 0; q < Q; ++q) s[q] = V8{0, 0, 0, 0, 0, 0, 0, 0};
  int j = 0;
  for (; j + 4 <= m; j += 4) {
    V8 c;
    std::memcpy(&c, c2 + 2 * j, sizeof c);
    for (int q = 0; q < Q; ++q) {
      V8 x;
      std::memcpy(&x, xs + q * n2 + 2 * j, sizeof x);
      s[q] += c * x;
    }
  }
  for (int q = 0; q < Q; ++q) {
    double t[8];
    std::memcpy(t, &s[q], sizeof t);
    for (int jj = j; jj < m; ++jj) {
      t[0] += c2[2 * jj] * xs[q * n2 + 2 * jj];
      t[1] += c2[2 * jj + 1] * xs[q * n2 + 2 * jj + 1];
    }
    w[q] = (t[0] + t[2]) + (t[4] + t[6]);
    wd[q] = (t[1] + t[3]) + (t[5] + t[7]);
  }
}

#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
void projectRowsKernel(int m, int count, const double* __restrict c2, int rows, const double* __restrict xs,
                       double* __restrict w, double* __restrict wd) {
  const std::ptrdiff_t n2 = 2 * static_cast<std::ptrdiff_t>(m);
  for (int p = 0; p < count; ++p) {
    const double* cp = c2 + p * n2;
    double* wp = w + static_cast<std::ptrdiff_t>(p) * rows;
    double* wdp = wd + static_cast<std::ptrdiff_t>(p) * rows;
    int r = 0;
    for (; r + 4 <= rows; r += 4) projectRows<4>(m, cp, xs + r * n2, wp + r, wdp + r);
    switch (rows - r) {
      case 3: projectRows<3>(m, cp, xs + r * n2, wp + r, wdp + r); break;
      case 2: projectRows<2>(m, cp, xs + r * n2, wp + r, wdp + r); break;
      case 1: projectRows<1>(m, cp, xs + r * n2, wp + r, wdp + r); break;
      default: break;
    }
  }
}

}  // namespace

HigherModes::Split HigherModes::split(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta,
                                      const Eigen::VectorXd& gen_mass, const Eigen::MatrixXd& participation,
                                      const Eigen::MatrixXd& rows, double above) {
  const Eigen::Index m = omega.size();
  if (zeta.size() != m || gen_mass.size() != m || participation.rows() != m || rows.cols() != m)
    throw std::invalid_argument("HigherModes: participation and rows must have one row/column per mode");
  if (!(above > 0)) throw std::invalid_argument("HigherModes: quasi_static_above must be positive");
  std::vector<Eigen::Index> dyn;
  Split s;
  s.flex = Eigen::MatrixXd::Zero(rows.rows(), participation.cols());
  for (Eigen::Index j = 0; j < m; ++j) {
    if (!(omega(j) > above)) {
      dyn.push_back(j);
      continue;
    }
    // Static flexibility of mode j at the attachments per unit input: rows·part/(ω²M).
    const double k = omega(j) * omega(j) * gen_mass(j);
    if (!(k > 0) || !std::isfinite(k)) throw std::invalid_argument("HigherModes: a mode's stiffness is not finite");
    s.flex += rows.col(j) * participation.row(j) / k;
    ++s.quasi_static;
  }
  const auto n = static_cast<Eigen::Index>(dyn.size());
  s.omega.resize(n);
  s.zeta.resize(n);
  s.mass.resize(n);
  s.part.resize(n, participation.cols());
  s.rows.resize(rows.rows(), n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index j = dyn[static_cast<size_t>(i)];
    s.omega(i) = omega(j);
    s.zeta(i) = zeta(j);
    s.mass(i) = gen_mass(j);
    s.part.row(i) = participation.row(j);
    s.rows.col(i) = rows.col(j);
  }
  return s;
}

HigherModes::HigherModes(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta,
                         const Eigen::VectorXd& gen_mass, const Eigen::MatrixXd& participation,
                         const Eigen::MatrixXd& rows, double dt, int window, BetweenSamples between,
                         double quasi_static_above)
    : HigherModes(split(omega, zeta, gen_mass, participation, rows, quasi_static_above), dt, window, between) {}

HigherModes::HigherModes(Split s, double dt, int window, BetweenSamples between)
    : m_(static_cast<int>(s.omega.size())),
      ng_(static_cast<int>(s.rows.rows())),
      n_qs_(s.quasi_static),
      dt_(dt),
      flex_(std::move(s.flex)),
      part_(std::move(s.part)),
      rows_(std::move(s.rows)),
      ir_(s.omega, s.zeta, s.mass, rows_, dt, part_, kSeriesUpTo) {
  const Eigen::VectorXd &omega = s.omega, &zeta = s.zeta, &gen_mass = s.mass;
  const Eigen::MatrixXd& participation = part_;
  const Eigen::MatrixXd& rows = rows_;
  if (window < 1) throw std::invalid_argument("HigherModes: window must be at least 1 sample");
  for (int j = 0; j < m_; ++j) rec_.push_back(discretize(omega(j), zeta(j), gen_mass(j), dt));
  for (std::vector<double>& c : coef_) c.resize(m_);
  for (int j = 0; j < m_; ++j) {
    const ModeRecurrence& r = rec_[j];
    const double v[8] = {r.a(0, 0), r.a(0, 1), r.a(1, 0), r.a(1, 1), r.b0(0), r.b1(0), r.b0(1), r.b1(1)};
    for (int i = 0; i < 8; ++i) coef_[i][j] = v[i];
  }
  rows2_.resize(static_cast<size_t>(ng_) * 2 * m_);
  for (int g = 0; g < ng_; ++g) {
    double* r2 = rows2_.data() + static_cast<size_t>(g) * 2 * m_;
    for (int j = 0; j < m_; ++j) r2[2 * j] = r2[2 * j + 1] = rows(g, j);
  }
  u_.setZero(window + 2, participation.cols());
  follow_off_.reserve(static_cast<size_t>(participation.cols()));  // follow() does not allocate
  curv_.reserve(static_cast<size_t>(participation.cols()));
  told_.assign(static_cast<size_t>(participation.cols()), 0.0);
  cur_x_.setZero(2, m_);
  exact_capable_ = between == BetweenSamples::Exact;
  const int ni = static_cast<int>(participation.cols());
  if (exact_capable_ && m_ > 0) {
    exact_order_ = polynomialOrderFor(omega, gen_mass, participation, rows, dt);
    order_ = exact_order_;
  }
  if (exact_order_ > 0) {
    // ŵ_n = dt^n/n!·w^(n): per mode, q's scaled derivatives d̂_n = α_n·q + β_n·q̇ +
    // γ_n·f/M + δ_n·ḟ/M by the modal equation (f linear inside the interval):
    // d̂_n = −(2ζω·dt/n)·d̂_{n−1} − ((ω·dt)²/(n(n − 1)))·d̂_{n−2}, plus dt²/2·f/M at n = 2
    // and dt³/6·ḟ/M at n = 3; ḟ = part·Δu/dt.
    const int P = exact_order_;
    nproj_ = P + 1;
    wts_.assign(static_cast<size_t>(P - 1) * ng_ * 2 * m_, 0.0);
    gin_.setZero((P - 1) * ng_, ni);
    din_.setZero((P - 1) * ng_, ni);
    std::vector<double> al(P + 1), be(P + 1), ga(P + 1), de(P + 1);
    for (int j = 0; j < m_; ++j) {
      const double h = dt, c1 = 2.0 * zeta(j) * omega(j) * h, c2 = omega(j) * h * omega(j) * h;
      al[0] = 1, be[0] = 0, ga[0] = 0, de[0] = 0;
      al[1] = 0, be[1] = h, ga[1] = 0, de[1] = 0;
      for (int n = 2; n <= P; ++n) {
        const double a = -c1 / n, b = -c2 / (n * (n - 1.0));
        al[n] = a * al[n - 1] + b * al[n - 2];
        be[n] = a * be[n - 1] + b * be[n - 2];
        ga[n] = a * ga[n - 1] + b * ga[n - 2] + (n == 2 ? 0.5 * h * h : 0.0);
        de[n] = a * de[n - 1] + b * de[n - 2] + (n == 3 ? h * h * h / 6.0 : 0.0);
        for (int g = 0; g < ng_; ++g) {
          const int row = (n - 2) * ng_ + g;
          double* wt = wts_.data() + static_cast<size_t>(row) * 2 * m_;
          wt[2 * j] = rows(g, j) * al[n];
          wt[2 * j + 1] = rows(g, j) * be[n];
          for (int i = 0; i < ni; ++i) {
            const double pm = rows(g, j) * participation(j, i) / gen_mass(j);
            gin_(row, i) += pm * ga[n];
            din_(row, i) += pm * de[n] / h;
          }
        }
      }
    }
    binom_.resize(P + 1);
    binom_[0] = 1.0;
    for (int k = 1; k <= P; ++k) binom_[k] = binom_[k - 1] * (P + k) / k;  // C(P + k, k)
    // Every interval of the window (n0 − 1 … n0 + window: at() keeps k there).
    poly_.assign(static_cast<size_t>(window + 2) * ng_ * 2 * (P + 1), 0.0);
    poly_ok_.assign(static_cast<size_t>(window + 2), 0);
    ya_.assign(P + 1, 0.0);
    yb_.assign(P + 1, 0.0);
  }
  if (between == BetweenSamples::Exact) {
    // Samples n0 − 1 … n0 + window + 1: the window's, the next window's first, and the
    // one after (the interval the time history may end in).
    cache_rows_ = window + 3;
    xs_.assign(static_cast<size_t>(cache_rows_) * 2 * m_, 0.0);
  }
  f0_.setZero(m_);
  f1_.setZero(m_);
  between_ = between;
  step_x_.setZero(2, m_);
  {  // Hermite's buffers (an Exact one may be switched to it: setBetween())
    samples_.setZero(window + 3, nproj_ * ng_);
    last_x_.setZero(2, m_);
    w_.setZero(ng_);
    wd_.setZero(ng_);
    proj_a_.assign(static_cast<size_t>(std::max(nproj_ - 2, 0) * ng_), 0.0);
    proj_b_.assign(proj_a_.size(), 0.0);
  }
  if (exact_capable_ && window <= kConvolveUpTo && m_ > 0) {
    // The response to a unit input i at sample 0: x_0 = B1·p_i (its hold from sample −1),
    // x_1 = A·x_0 + B0·p_i (its hold to sample 1), x_j = A·x_{j−1}; projected.
    impulse_.setZero(static_cast<Eigen::Index>(ni) * (window + 3), nproj_ * ng_);
    free_.setZero(window + 3, nproj_ * ng_);
    free_states_.assign(static_cast<size_t>(window + 3) * 2 * m_, 0.0);
    free_w_.assign(static_cast<size_t>(window + 3) * nproj_ * ng_, 0.0);
    free_wd_.assign(free_w_.size(), 0.0);
    free_x_.setZero(2, m_);
    free_u_.setZero(ni);
    Eigen::VectorXd zero = Eigen::VectorXd::Zero(m_), unit(m_);
    const double* c[8];
    for (int i = 0; i < 8; ++i) c[i] = coef_[i].data();
    for (int i = 0; i < ni; ++i) {
      for (int j = 0; j < m_; ++j) unit(j) = participation(j, i);
      Eigen::MatrixXd x = Eigen::MatrixXd::Zero(2, m_), y(2, m_);
      for (int j = 0; j < window + 3; ++j) {
        // From sample j − 1 to j: the unit force at j (j = 0) or at j − 1 (j = 1).
        stepKernel(m_, c, (j == 1 ? unit : zero).data(), (j == 0 ? unit : zero).data(), x.data(), y.data());
        x.swap(y);
        projectAll(x.data(), &impulse_(i * (window + 3) + j, 0));
      }
    }
    // The causal inputs' step and ramp responses (follow()).
    step_ = impulse_;
    ramp_ = impulse_;
    quad_ = impulse_;
    for (int i = 0; i < ni; ++i) {
      for (int j = 0; j < window + 3; ++j) {
        const int row = i * (window + 3) + j;
        if (j == 0) continue;  // step(0) = ramp(0) = impulse(0)
        step_.row(row) += step_.row(row - 1);
        ramp_.row(row) = ramp_.row(row - 1) + step_.row(row);
        quad_.row(row) = quad_.row(row - 1) + ramp_.row(row);
      }
    }
    known_.setZero(window + 3, nproj_ * ng_);
  }
}

void HigherModes::setBetween(BetweenSamples between) {
  if (between == BetweenSamples::Exact && !exact_capable_)
    throw std::logic_error("HigherModes::setBetween: built for the Hermite interpolant only");
  if (between != between_) ready_ = false;
  between_ = between;
  order_ = between == BetweenSamples::Hermite ? 1 : exact_order_;
}

HigherModesState HigherModes::initialState() const {
  HigherModesState st;
  st.x = Eigen::MatrixXd::Zero(2, m_);
  st.u = Eigen::VectorXd::Zero(part_.cols());
  return st;
}

void HigherModes::setWindow(const HigherModesState& st, const stream::Chunk& u) {
  const int rows = u.rows;
  if (rows < 1 || rows + 2 > u_.rows() || u.columns() != u_.cols() || st.x.cols() != m_ || st.u.size() != u_.cols())
    throw std::invalid_argument("HigherModes::setWindow: the window does not fit");
  n0_ = st.step;
  rows_in_ = rows;
  u_.row(0) = st.u.transpose();
  u_.middleRows(1, rows) = u.data.topRows(rows);
  // Past the last sample: linearly from the last two (held with one sample).
  if (rows >= 2) {
    u_.row(rows + 1) = 2.0 * u_.row(rows) - u_.row(rows - 1);
  } else {
    u_.row(rows + 1) = u_.row(rows);
  }
  cur_x_ = st.x;
  cur_k_ = n0_ - 1;
  has_begun_ = ready_ = false;
  if (exact_capable_) {
    std::copy(st.x.data(), st.x.data() + 2 * m_, xs_.data());
    cached_ = 1;
  }
}

void HigherModes::prepare() {
  // From the window's start state (stateAt() may have moved cur_x_ since).
  if (exact_capable_) std::copy(xs_.data(), xs_.data() + 2 * m_, cur_x_.data());
  cur_k_ = n0_ - 1;
  valid_rows_ = rows_in_ + 3;  // every row (unless causal: convolve())
  dropPolynomials(0);          // they are made from samples_, made again here
  if (impulse_.rows() > 0) {
    convolve();
  } else {
    sweep();
  }
  ready_ = true;
}

void HigherModes::convolve() {
  const int ni = static_cast<int>(u_.cols()), last = rows_in_ + 2, used = usedColumns();
  // The free response: once a window (its passes start from the same state and input).
  if (free_n0_ != n0_ || free_x_ != cur_x_ || free_u_ != u_.row(0).transpose()) {
    free_n0_ = n0_;
    free_x_ = cur_x_;
    free_u_ = u_.row(0).transpose();
    modalForce(n0_ - 1, f0_);
    f1_.setZero();
    const double* c[8];
    for (int i = 0; i < 8; ++i) c[i] = coef_[i].data();
    // The states first, then every projection of them (each projection's coefficients
    // read once for four states: projectAll() state by state, the same sums).
    const size_t n2 = 2 * static_cast<size_t>(m_);
    for (int r = 0;; ++r) {
      std::copy(cur_x_.data(), cur_x_.data() + n2, free_states_.data() + r * n2);
      if (r == last) break;
      stepKernel(m_, c, f0_.data(), f1_.data(), cur_x_.data(), step_x_.data());
      cur_x_.swap(step_x_);
      f0_.setZero();
    }
    cur_x_ = free_x_;
    const int rows = last + 1, np = nproj_ * ng_;
    // rows2_ (w, ẇ per gear) and wts_ (the scaled derivatives', q's part and q̇'s) are
    // separate arrays: a call each.
    projectRowsKernel(m_, ng_, rows2_.data(), rows, free_states_.data(), free_w_.data(), free_wd_.data());
    if (nproj_ > 2) {
      projectRowsKernel(m_, (nproj_ - 2) * ng_, wts_.data(), rows, free_states_.data(),
                        free_w_.data() + static_cast<size_t>(ng_) * rows, free_wd_.data() + static_cast<size_t>(ng_) * rows);
    }
    for (int r = 0; r < rows; ++r) {
      double* row = &free_(r, 0);
      for (int g = 0; g < ng_; ++g) {
        row[g] = free_w_[static_cast<size_t>(g) * rows + r];
        row[ng_ + g] = free_wd_[static_cast<size_t>(g) * rows + r];
      }
      for (int i = ng_; i < np - ng_; ++i)
        row[ng_ + i] = free_w_[static_cast<size_t>(i) * rows + r] + free_wd_[static_cast<size_t>(i) * rows + r];
    }
  }
  // The free response plus each input's response from its sample on (rows r ≥ s of
  // samples_ and rows 0 … last − s of its impulse response: contiguous, one long sum).
  // Causal (follow()): into known_, the inputs not followed now, the followed ones as
  // they are told (sampled()), and each row of samples_ as it is asked for (ensureRows()).
  stream::RowMatrix& out = follow_n_ > 0 ? known_ : samples_;
  for (int r = 0; r <= last; ++r)
    for (int k = 0; k < used; ++k) out(r, k) = free_(r, k);
  for (int s = 1; s <= last; ++s) addResponse(out, s, follow_n_, ni, used);
  if (follow_n_ > 0) {
    // Before anything is told, the inputs ahead are the parabola through the window's
    // first three (its start's and the two after as set): the window's, if it is one.
    known_k_ = valid_rows_ = 0;
    for (int g = 0; g < follow_n_; ++g) curv_[static_cast<size_t>(g)] = u_(2, g) - 2.0 * u_(1, g) + u_(0, g);
  }
}

void HigherModes::addResponse(stream::RowMatrix& out, int s, int i0, int i1, int used, const double* u) {
  const int nc = nproj_ * ng_, last = rows_in_ + 2;
  const int lags = static_cast<int>(impulse_.rows()) / static_cast<int>(u_.cols());
  if (!u) u = &u_(std::min(s, rows_in_ + 1), 0);
  for (int i = i0; i < i1; ++i) {
    const double ui = u[i];
    const double* h = &impulse_(static_cast<Eigen::Index>(i) * lags, 0);
    if (used == nc) {
      axpyKernel((last - s + 1) * nc, h, ui, &out(s, 0));
    } else {
      for (int r = 0; r <= last - s; ++r) axpyKernel(used, h + static_cast<std::ptrdiff_t>(r) * nc, ui, &out(s + r, 0));
    }
  }
}

void HigherModes::ensureRows(int upto) {
  // Row r past the last sample told (k): known_ plus each followed input's parabola from
  // k, u_k + s·h + c·h(h + 1)/2 at the samples k + h (s, c: its first and second
  // differences at k): its step, ramp and quad responses r − k − 1 samples on. The row
  // after the window's extrapolated one holds it (u_'s rows end there): that row, the
  // last, has its own input's lag-0 share times the parabola's last rise (s + c·h) less.
  const int ni = static_cast<int>(u_.cols()), used = usedColumns();
  const int lags = static_cast<int>(impulse_.rows()) / ni, k = known_k_, last = rows_in_ + 2;
  for (int r = valid_rows_; r <= upto; ++r) {
    double* out = &samples_(r, 0);
    const double* kn = &known_(r, 0);
    for (int l = 0; l < used; ++l) out[l] = kn[l];
    if (r <= k) continue;
    for (int g = 0; g < follow_n_; ++g) {
      // u_'s next row is the parabola's first step ahead: s + c.
      const double uk = u_(k, g), slope = u_(std::min(k + 1, rows_in_ + 1), g) - uk;
      const double* st = &step_(static_cast<Eigen::Index>(g) * lags + (r - k - 1), 0);
      const double* rp = &ramp_(static_cast<Eigen::Index>(g) * lags + (r - k - 1), 0);
      const double* qd = &quad_(static_cast<Eigen::Index>(g) * lags + (r - k - 1), 0);
      const double c = curv_[static_cast<size_t>(g)], sl = slope - c;
      parabolaKernel(used, st, rp, qd, uk, sl, c, out);
      if (r == last) {
        const double* h0 = &impulse_(static_cast<Eigen::Index>(g) * lags, 0);
        const double d = sl + c * static_cast<double>(last - k);
        for (int l = 0; l < used; ++l) out[l] -= h0[l] * d;
      }
    }
  }
  valid_rows_ = std::max(valid_rows_, upto + 1);
}

void HigherModes::follow(const double* offsets, int n) {
  if (n > 0 && !canFollow()) throw std::logic_error("HigherModes::follow: built Hermite or for long windows");
  if (n > static_cast<int>(u_.cols())) throw std::invalid_argument("HigherModes::follow: more inputs than it has");
  follow_off_.assign(offsets, offsets + n);
  curv_.assign(static_cast<size_t>(n), 0.0);
  follow_n_ = n;
  ready_ = false;
}

void HigherModes::sampled(long step, const double* strut_force) {
  if (follow_n_ == 0) return;
  const long r = step - (n0_ - 1);
  if (r < 1 || r > rows_in_) return;
  if (!ready_) prepare();  // before u_ changes: known_ is made from it
  const bool again = r == known_k_;  // the last sample told, told again: its change
  // The samples after it on the parabola through it and the two before (the line through
  // it and the one before if that is the window's start: u_'s row 0).
  for (int g = 0; g < follow_n_; ++g) {
    const double v = strut_force[g] - follow_off_[static_cast<size_t>(g)];
    const BackwardParabola p =
        r >= 2 ? BackwardParabola(v, u_(r - 1, g), u_(r - 2, g)) : BackwardParabola::line(v, u_(r - 1, g));
    curv_[static_cast<size_t>(g)] = p.d2;
    told_[static_cast<size_t>(g)] = again ? v - u_(r, g) : v;
    u_(r, g) = v;
    for (long q = r + 1; q <= rows_in_ + 1; ++q) u_(q, g) = p.at(static_cast<double>(q - r));
  }
  // Its response into known_.
  addResponse(known_, static_cast<int>(r), 0, follow_n_, usedColumns(), told_.data());
  known_k_ = static_cast<int>(r);
  valid_rows_ = std::min(valid_rows_, static_cast<int>(r));
  dropPolynomials(r - 1);  // the intervals from sample step − 1 on: they read its row
}

void HigherModes::sweep() {
  // From sample n0 − 1 to n0 + rows + 1, as stateAt() steps (the same states): the time
  // history ends on sample n0 + rows, the next window's first, and may evaluate there.
  modalForce(cur_k_, f0_);
  for (int r = 0;; ++r) {
    projectAll(cur_x_.data(), &samples_(r, 0));
    if (r == rows_in_) last_x_ = cur_x_;  // sample n0 + rows − 1
    if (r == rows_in_ + 2) break;
    step(cur_k_, cur_x_.data(), step_x_.data());
    cur_x_.swap(step_x_);
    ++cur_k_;
  }
}

void HigherModes::commit(HigherModesState& st) {
  st.step = n0_ + rows_in_;
  if (order_ >= 1 && impulse_.rows() == 0) {
    if (!ready_) prepare();  // the sweep's last state
    st.x = last_x_;
  } else {
    const double* x = stateAt(n0_ + rows_in_ - 1);
    std::copy(x, x + 2 * m_, st.x.data());
  }
  st.u = u_.row(rows_in_).transpose();
}

long HigherModes::interval(double t, double& tau) const {
  const long k = vm::floorIndex(t / dt_ + 1e-9);
  tau = t - static_cast<double>(k) * dt_;
  return k;
}

long HigherModes::inputRow(long k) const {
  // Rows beyond the extrapolated one hold it.
  return std::min<long>(k - (n0_ - 1), rows_in_ + 1);
}

void HigherModes::modalForce(long k, Eigen::VectorXd& f) const {
  const long r = inputRow(k);
  if (m_ == 0) return;
  // A few inputs: by hand (Eigen's matrix-vector product costs more at these sizes).
  const double* u = &u_(r, 0);
  const int ni = static_cast<int>(part_.cols());
  for (int j = 0; j < m_; ++j) f(j) = part_(j, 0) * u[0];
  for (int i = 1; i < ni; ++i) {
    const double* p = &part_(0, i);
    for (int j = 0; j < m_; ++j) f(j) += p[j] * u[i];
  }
}

const double* HigherModes::stateAt(long k) {
  const long r = k - (n0_ - 1);  // ≥ 0: at() keeps k in the window
  if (r < cached_) return xs_.data() + static_cast<size_t>(r) * 2 * m_;
  // Each sample's state is stepped once a window and kept: the time history comes back
  // to earlier samples (a rejected step, the dense output at the samples a step covers).
  if (cached_ < cache_rows_) {
    modalForce(n0_ - 1 + cached_ - 1, f0_);
    for (; cached_ <= r && cached_ < cache_rows_; ++cached_) {
      const double* x = xs_.data() + static_cast<size_t>(cached_ - 1) * 2 * m_;
      step(n0_ - 1 + cached_ - 1, x, xs_.data() + static_cast<size_t>(cached_) * 2 * m_);
    }
    if (r < cached_) return xs_.data() + static_cast<size_t>(r) * 2 * m_;
  }
  // Past the kept samples (not asked for by the time history): from the last of them.
  const double* last = xs_.data() + static_cast<size_t>(cached_ - 1) * 2 * m_;
  std::copy(last, last + 2 * m_, cur_x_.data());
  cur_k_ = n0_ - 1 + cached_ - 1;
  modalForce(cur_k_, f0_);
  for (; cur_k_ < k; ++cur_k_) {
    step(cur_k_, cur_x_.data(), step_x_.data());
    cur_x_.swap(step_x_);
  }
  return cur_x_.data();
}

namespace {

// One recurrence step of m modes (x, out: 2 × m column-major, q_j at [2j], q̇_j at
// [2j + 1]; c: the eight coefficient arrays). Built for AVX2 and the baseline, without
// FMA contraction (the file's flags): the same bits on either.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
void stepKernel(int m, const double* const* c, const double* __restrict f0, const double* __restrict f1,
                const double* __restrict xs, double* __restrict o) {
  const double *a00 = c[0], *a01 = c[1], *a10 = c[2], *a11 = c[3];
  const double *b00 = c[4], *b10 = c[5], *b01 = c[6], *b11 = c[7];
  for (int j = 0; j < m; ++j) {
    const double q = xs[2 * j], v = xs[2 * j + 1];
    o[2 * j] = a00[j] * q + a01[j] * v + b00[j] * f0[j] + b10[j] * f1[j];
    o[2 * j + 1] = a10[j] * q + a11[j] * v + b01[j] * f0[j] + b11[j] * f1[j];
  }
}

}  // namespace

void HigherModes::project(const double* x, double* w, double* wd) const {
  projectRowsKernel(m_, ng_, rows2_.data(), 1, x, w, wd);
}

void HigherModes::projectAll(const double* x, double* row) {
  project(x, w_.data(), wd_.data());
  for (int g = 0; g < ng_; ++g) {
    row[g] = w_(g);
    row[ng_ + g] = wd_(g);
  }
  if (nproj_ <= 2) return;
  // The scaled derivatives' state parts, q's plus q̇'s (wts_'s arrays follow one another).
  const int nd = (nproj_ - 2) * ng_;
  projectRowsKernel(m_, nd, wts_.data(), 1, x, proj_a_.data(), proj_b_.data());
  for (int i = 0; i < nd; ++i) row[2 * ng_ + i] = proj_a_[static_cast<size_t>(i)] + proj_b_[static_cast<size_t>(i)];
}

void HigherModes::beginPolynomial(long k) {
  // ŵ_n at both ends of interval k (the state parts kept in samples_, the inputs' added
  // here: each end's own and the interval's change), then the two-point Hermite
  // polynomial p(x), x = τ/dt, with p's Taylor coefficients ŵ_n at x = 0 and at x = 1:
  // p = (1 − x)^(P+1)·A(x) + x^(P+1)·B(1 − x), A's and B's coefficients a_n =
  // Σ_k C(P + k, k)·ŵ_{n−k}(0), b_n the same of (−1)^n·ŵ_n(1) (1/(1 − x)^(P+1)'s series
  // times the ends' Taylor polynomials, to degree P).
  const int P = order_, ni = static_cast<int>(u_.cols());
  const long r = k - (n0_ - 1);
  double* poly = polynomial(r);
  const double* ua = &u_(inputRow(k), 0);
  const double* ub = &u_(inputRow(k + 1), 0);
  for (int g = 0; g < ng_; ++g) {
    ya_[0] = samples_(r, g);
    yb_[0] = samples_(r + 1, g);
    ya_[1] = dt_ * samples_(r, ng_ + g);
    yb_[1] = -dt_ * samples_(r + 1, ng_ + g);
    for (int n = 2; n <= P; ++n) {
      const int row = (n - 2) * ng_ + g;
      double a = samples_(r, n * ng_ + g), b = samples_(r + 1, n * ng_ + g);
      for (int i = 0; i < ni; ++i) {
        const double du = din_(row, i) * (ub[i] - ua[i]);
        a += gin_(row, i) * ua[i] + du;
        b += gin_(row, i) * ub[i] + du;
      }
      ya_[n] = a;
      yb_[n] = n % 2 == 0 ? b : -b;
    }
    double* c = poly + static_cast<size_t>(g) * 2 * (P + 1);
    for (int n = 0; n <= P; ++n) {
      double sa = 0.0, sb = 0.0;
      for (int j = 0; j <= n; ++j) {
        sa += binom_[j] * ya_[n - j];
        sb += binom_[j] * yb_[n - j];
      }
      c[n] = sa;
      c[P + 1 + n] = sb;
    }
  }
  poly_ok_[static_cast<size_t>(r)] = 1;
}

void HigherModes::dropPolynomials(long from) {
  for (size_t r = static_cast<size_t>(std::max(from, 0L)); r < poly_ok_.size(); ++r) poly_ok_[r] = 0;
}

void HigherModes::step(long k, const double* x, double* out) {
  modalForce(k + 1, f1_);
  const double* c[8];
  for (int i = 0; i < 8; ++i) c[i] = coef_[i].data();
  stepKernel(m_, c, f0_.data(), f1_.data(), x, out);
  f0_.swap(f1_);
}

void HigherModes::from(double) {
  // Nothing to do: the window's sample states are kept as they are first reached.
}

void HigherModes::addQuasiStatic(long k, double tau, double* w, double* wd) const {
  // The held inputs of interval k, at τ.
  const long r0 = inputRow(k), r1 = inputRow(k + 1);
  const int ni = static_cast<int>(flex_.cols());
  const double a = tau / dt_;
  for (int g = 0; g < ng_; ++g) {
    double y = 0.0, yd = 0.0;
    for (int i = 0; i < ni; ++i) {
      const double u0 = u_(r0, i), du = u_(r1, i) - u0;
      y += flex_(g, i) * (u0 + a * du);
      yd += flex_(g, i) * du;
    }
    w[g] += y;
    wd[g] += yd / dt_;
  }
}

void HigherModes::at(double t, double* w, double* wd) {
  double tau;
  long k = interval(t, tau);
  if (k < n0_ - 1) k = n0_ - 1, tau = t - static_cast<double>(k) * dt_;
  // Hermite and the polynomial: past the interval after the window's (not asked for by
  // the time history, which ends on the next window's first sample), that interval's
  // polynomial, extended.
  if (order_ >= 1 && k > n0_ + rows_in_)
    k = n0_ + rows_in_, tau = t - static_cast<double>(k) * dt_;
  dynamicAt(k, tau, w, wd);
  if (n_qs_ > 0) addQuasiStatic(k, tau, w, wd);
}

void HigherModes::dynamicAt(long k, double tau, double* w, double* wd) {
  if (m_ == 0) {
    for (int g = 0; g < ng_; ++g) w[g] = wd[g] = 0.0;
    return;
  }
  if (order_ >= 2) {
    if (!ready_) prepare();
    const long r = k - (n0_ - 1);
    const int P = order_;
    if (tau == 0.0) {
      // On sample k (the dense output's samples, the causal pass's): the polynomial below
      // at x = 0, operation by operation, from the interval's start alone: A = a_0 = ŵ_0,
      // A' = a_1 = ŵ_1 + (P + 1)·ŵ_0, w = A, ẇ = ((P + 1)·(−A) + A')/dt (the same bits,
      // without the interval's polynomial, which the samples that no stage falls beyond
      // were the only ones to need).
      if (r >= valid_rows_) ensureRows(static_cast<int>(r));
      for (int g = 0; g < ng_; ++g) {
        const double a0 = samples_(r, g), x1 = binom_[1] * a0, a1 = dt_ * samples_(r, ng_ + g) + x1;
        w[g] = a0;
        wd[g] = (-x1 + a1) / dt_;
      }
      return;
    }
    if (r + 1 >= valid_rows_) ensureRows(static_cast<int>(r + 1));
    if (!poly_ok_[static_cast<size_t>(r)]) beginPolynomial(k);
    const double* poly = polynomial(r);
    const double x = tau / dt_, y = 1.0 - x;
    double xp = 1.0, yp = 1.0;  // x^P, y^P
    for (int n = 0; n < P; ++n) xp *= x, yp *= y;
    for (int g = 0; g < ng_; ++g) {
      const double* a = poly + static_cast<size_t>(g) * 2 * (P + 1);
      const double* b = a + P + 1;
      double A = a[P], dA = 0.0, B = b[P], dB = 0.0;
      for (int n = P - 1; n >= 0; --n) {
        dA = dA * x + A;
        A = A * x + a[n];
        dB = dB * y + B;
        B = B * y + b[n];
      }
      w[g] = y * yp * A + x * xp * B;
      wd[g] = ((P + 1) * (xp * B - yp * A) + y * yp * dA - x * xp * dB) / dt_;
    }
    return;
  }
  if (order_ == 1) {
    if (!ready_) prepare();
    const long r = k - (n0_ - 1);
    if (r + 1 >= valid_rows_) ensureRows(static_cast<int>(r + 1));
    for (int g = 0; g < ng_; ++g) {
      const HermiteValue v = hermite(tau, 0.0, dt_, samples_(r, g), samples_(r + 1, g), samples_(r, ng_ + g),
                                     samples_(r + 1, ng_ + g));
      w[g] = v.value;
      wd[g] = v.slope;
    }
    return;
  }
  const double* x = stateAt(k);
  if (std::abs(tau) <= 1e-9 * dt_) {
    project(x, w, wd);  // on a sample: the state there
    return;
  }
  if (!has_begun_ || begun_ != k) {
    ir_.beginInputs(x, &u_(inputRow(k), 0), &u_(inputRow(k + 1), 0));
    begun_ = k;
    has_begun_ = true;
  }
  ir_.eval(tau, w, wd);
}

}  // namespace taxidyn::synth
