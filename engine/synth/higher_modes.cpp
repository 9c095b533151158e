#include "taxidyn/synth/higher_modes.hpp"

#include <cmath>
#include <stdexcept>

namespace taxidyn::synth {

HigherModes::HigherModes(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta,
                         const Eigen::VectorXd& gen_mass, const Eigen::MatrixXd& participation,
                         const Eigen::MatrixXd& rows, double dt, int window)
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
  u_.setZero(window + 2, participation.cols());
  for (Eigen::MatrixXd* x : {&start_x_, &cur_x_, &snap_x_}) x->setZero(2, m_);
  f0_.setZero(m_);
  f1_.setZero(m_);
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
}

void HigherModes::commit(HigherModesState& st) {
  const long last = n0_ + rows_in_ - 1;
  moveTo(last);
  st.step = n0_ + rows_in_;
  st.x = cur_x_;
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
    for (int j = 0; j < m_; ++j) {
      const ModeRecurrence& r = rec_[j];
      const double q = cur_x_(0, j), v = cur_x_(1, j);
      cur_x_(0, j) = r.a(0, 0) * q + r.a(0, 1) * v + r.b0(0) * f0_(j) + r.b1(0) * f1_(j);
      cur_x_(1, j) = r.a(1, 0) * q + r.a(1, 1) * v + r.b0(1) * f0_(j) + r.b1(1) * f1_(j);
    }
    f0_.swap(f1_);
    ++cur_k_;
  }
}

void HigherModes::from(double t) {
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
