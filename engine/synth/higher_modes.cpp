#include "taxidyn/synth/higher_modes.hpp"

#include <cmath>
#include <stdexcept>

#include "taxidyn/common/hermite.hpp"

namespace taxidyn::synth {

HigherModes::HigherModes(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta,
                         const Eigen::VectorXd& gen_mass, const Eigen::MatrixXd& participation,
                         const Eigen::MatrixXd& rows, double dt, int window, BetweenSamples between)
    : m_(static_cast<int>(omega.size())),
      ng_(static_cast<int>(rows.rows())),
      dt_(dt),
      part_(participation),
      rows_(rows),
      ir_(omega, zeta, gen_mass, rows, dt) {
  if (participation.rows() != m_ || rows.cols() != m_)
    throw std::invalid_argument("HigherModes: participation and rows must have one row/column per mode");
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
  for (Eigen::MatrixXd* x : {&start_x_, &cur_x_, &snap_x_}) x->setZero(2, m_);
  f0_.setZero(m_);
  f1_.setZero(m_);
  between_ = between;
  step_x_.setZero(2, m_);
  if (between_ == BetweenSamples::Hermite) {
    samples_.setZero(window + 3, 2 * ng_);
    last_x_.setZero(2, m_);
    w_.setZero(ng_);
    wd_.setZero(ng_);
  }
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
  start_x_ = st.x;
  cur_x_ = st.x;
  snap_x_ = st.x;
  cur_k_ = snap_k_ = n0_ - 1;
  has_begun_ = false;
  if (between_ == BetweenSamples::Hermite) sweep();
}

void HigherModes::sweep() {
  // From sample n0 − 1 to n0 + rows + 1, as moveTo() steps (the same states): the time
  // history ends on sample n0 + rows, the next window's first, and may evaluate there.
  modalForce(cur_k_, f0_);
  for (int r = 0;; ++r) {
    project(cur_x_, w_, wd_);
    for (int g = 0; g < ng_; ++g) {
      samples_(r, g) = w_(g);
      samples_(r, ng_ + g) = wd_(g);
    }
    if (r == rows_in_) last_x_ = cur_x_;  // sample n0 + rows − 1
    if (r == rows_in_ + 2) break;
    modalForce(cur_k_ + 1, f1_);
    step(cur_x_, step_x_);
    cur_x_.swap(step_x_);
    f0_.swap(f1_);
    ++cur_k_;
  }
}

void HigherModes::commit(HigherModesState& st) {
  st.step = n0_ + rows_in_;
  if (between_ == BetweenSamples::Hermite) {
    st.x = last_x_;
  } else {
    moveTo(n0_ + rows_in_ - 1);
    st.x = cur_x_;
  }
  st.u = u_.row(rows_in_).transpose();
}

long HigherModes::interval(double t, double& tau) const {
  const long k = static_cast<long>(std::floor(t / dt_ + 1e-9));
  tau = t - static_cast<double>(k) * dt_;
  return k;
}

void HigherModes::modalForce(long k, Eigen::VectorXd& f) const {
  // Rows beyond the extrapolated one hold it.
  const long r = std::min<long>(k - (n0_ - 1), rows_in_ + 1);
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

void HigherModes::moveTo(long k) {
  if (k < cur_k_) {
    if (k < snap_k_) {
      // Not asked for by the contract of from(); recomputed from the window's start.
      cur_x_ = start_x_;
      cur_k_ = n0_ - 1;
    } else {
      cur_x_ = snap_x_;
      cur_k_ = snap_k_;
    }
  }
  if (cur_k_ < k) modalForce(cur_k_, f0_);
  while (cur_k_ < k) {
    modalForce(cur_k_ + 1, f1_);
    step(cur_x_, step_x_);
    cur_x_.swap(step_x_);
    f0_.swap(f1_);
    ++cur_k_;
  }
}

namespace {

// Σ_j c_j·q_j and Σ_j c_j·q̇_j over m modes of the state xs (q_j at [2j], q̇_j at [2j + 1])
// with c2 = the coefficients twice each (c_j at [2j] and [2j + 1]): four partial sums
// each (a thousand modes' sum is otherwise one chain of additions), mode j in sum j mod 4,
// as eight lanes over the interleaved state. Built like stepKernel (the same bits on
// AVX2 and the baseline).
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
void projectKernel(int m, const double* __restrict c2, const double* __restrict xs, double& w, double& wd) {
  double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // s[2u]: q's sum u, s[2u + 1]: q̇'s
  int j = 0;
  for (; j + 4 <= m; j += 4) {
    for (int l = 0; l < 8; ++l) s[l] += c2[2 * j + l] * xs[2 * j + l];
  }
  for (; j < m; ++j) {
    s[0] += c2[2 * j] * xs[2 * j];
    s[1] += c2[2 * j + 1] * xs[2 * j + 1];
  }
  w = (s[0] + s[2]) + (s[4] + s[6]);
  wd = (s[1] + s[3]) + (s[5] + s[7]);
}

// One recurrence step of m modes (x, out: 2 × m column-major, q_j at [2j], q̇_j at
// [2j + 1]; c: the eight coefficient arrays). Built for AVX2 and the baseline, without
// FMA contraction (the file's flags): the same bits on either.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("avx2", "default")))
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

void HigherModes::project(const Eigen::MatrixXd& x, Eigen::VectorXd& w, Eigen::VectorXd& wd) const {
  for (int g = 0; g < ng_; ++g) projectKernel(m_, rows2_.data() + static_cast<size_t>(g) * 2 * m_, x.data(), w(g), wd(g));
}

void HigherModes::step(const Eigen::MatrixXd& x, Eigen::MatrixXd& out) const {
  const double* c[8];
  for (int i = 0; i < 8; ++i) c[i] = coef_[i].data();
  stepKernel(m_, c, f0_.data(), f1_.data(), x.data(), out.data());
}

void HigherModes::from(double t) {
  if (between_ == BetweenSamples::Hermite) return;  // the window's samples are known
  double tau;
  const long k = std::max(interval(t, tau), n0_ - 1);
  moveTo(k);
  snap_x_ = cur_x_;
  snap_k_ = cur_k_;
}

void HigherModes::at(double t, double* w, double* wd) {
  if (m_ == 0) {
    for (int g = 0; g < ng_; ++g) w[g] = wd[g] = 0.0;
    return;
  }
  double tau;
  long k = interval(t, tau);
  if (k < n0_ - 1) k = n0_ - 1, tau = t - static_cast<double>(k) * dt_;
  if (between_ == BetweenSamples::Hermite) {
    // Past the interval after the window's (not asked for by the time history, which
    // ends on the next window's first sample): that interval's cubic, extended.
    if (k > n0_ + rows_in_) k = n0_ + rows_in_, tau = t - static_cast<double>(k) * dt_;
    const long r = k - (n0_ - 1);
    for (int g = 0; g < ng_; ++g) {
      const HermiteValue v = hermite(tau, 0.0, dt_, samples_(r, g), samples_(r + 1, g), samples_(r, ng_ + g),
                                     samples_(r + 1, ng_ + g));
      w[g] = v.value;
      wd[g] = v.slope;
    }
    return;
  }
  moveTo(k);
  if (std::abs(tau) <= 1e-9 * dt_) {
    // On a sample: the state there.
    for (int g = 0; g < ng_; ++g) {
      w[g] = rows_.row(g).dot(cur_x_.row(0));
      wd[g] = rows_.row(g).dot(cur_x_.row(1));
    }
    return;
  }
  if (!has_begun_ || begun_ != k) {
    modalForce(k, f0_);
    modalForce(k + 1, f1_);
    ir_.begin(cur_x_, f0_, f1_);
    begun_ = k;
    has_begun_ = true;
  }
  ir_.eval(tau, w, wd);
}

}  // namespace taxidyn::synth
