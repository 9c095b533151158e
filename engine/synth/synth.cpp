#include "taxidyn/synth/synth.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace taxidyn::synth {

const char* backendName(Backend b) {
  switch (b) {
    case Backend::Fft: return "fft";
    case Backend::Split: return "split";
    case Backend::Recurrence: break;
  }
  return "recurrence";
}

namespace {

// The recurrence's step runs over blocks of kLanes modes, kStepCoefficients per mode.
constexpr int kLanes = 4, kStepCoefficients = 11;

// Smallest 5-smooth integer ≥ n (as fast for FFTW as a power of two).
int smoothSize(int n) {
  for (int k = n;; ++k) {
    int r = k;
    for (int p : {2, 3, 5}) {
      while (r % p == 0) r /= p;
    }
    if (r == 1) return k;
  }
}

}  // namespace

Synth::Synth(SynthParams p) : p_(std::move(p)), m_(static_cast<int>(p_.omega.size())) {
  for (int j = 0; j < m_; ++j) {
    rec_.push_back(discretize(p_.omega(j), p_.zeta(j), p_.gen_mass(j), p_.dt));
  }
  eq_ = ModalCoefficients(p_.omega, p_.zeta, p_.gen_mass);
  is_fast_.assign(m_, 0);
  for (int j = 0; j < m_; ++j) slow_.push_back(j);
  if (p_.backend == Backend::Recurrence) {
    compactSlowModes();
    return;
  }

  // FFT of size ≥ 2L: the window's linear convolution with an L-sample impulse
  // response does not wrap round.
  const int L = p_.window;
  n_ = smoothSize(2 * L);
  nc_ = n_ / 2 + 1;
  rbuf_ = fftwArray<double>(n_);
  rbuf2_ = fftwArray<double>(n_);
  cbuf_ = fftwArray<fftw_complex>(nc_);
  fwd_ = fftwPlan(fftw_plan_dft_r2c_1d(n_, rbuf_.get(), cbuf_.get(), FFTW_ESTIMATE), "synthesis's forward transform");
  inv_ = fftwPlan(fftw_plan_dft_c2r_1d(n_, cbuf_.get(), rbuf_.get(), FFTW_ESTIMATE), "synthesis's inverse transform");
  for (int i = 0; i < inputs(); ++i) uspec_.push_back(fftwArray<fftw_complex>(nc_));

  // Modes that decay within a window go into transfer functions (outputs given).
  outputs_ = static_cast<int>(p_.out_q.rows());
  for (int j = 0; j < m_ && outputs_ > 0; ++j) {
    if (decaysWithin(p_.omega(j), p_.zeta(j), p_.dt, L)) {
      is_fast_[j] = 1;
      fast_.push_back(j);
    }
  }
  slow_.clear();
  for (int j = 0; j < m_; ++j) {
    if (!is_fast_[j]) slow_.push_back(j);
  }
  compactSlowModes();
  for (int k = 0; k < outputs_ * inputs(); ++k) {
    tf_.push_back(fftwArray<fftw_complex>(nc_));
    for (int b = 0; b < nc_; ++b) tf_.back()[b][0] = tf_.back()[b][1] = 0.0;
  }
  for (int j = 0; j < m_; ++j) {
    if (!is_fast_[j] && p_.backend == Backend::Fft) {
      hq_.push_back(fftwArray<fftw_complex>(nc_));
      hv_.push_back(fftwArray<fftw_complex>(nc_));
      impulseSpectra(j, &hq_.back()[0][0], &hv_.back()[0][0]);
      continue;
    }
    hq_.push_back(nullptr);
    hv_.push_back(nullptr);
  }
  // The fast modes' transfer functions, T_cg = Σ_j P_jg·(Cq_cj·Hq_j + Cv_cj·Hv_j +
  // Ca_cj·Ha_j) with Ha = δ/M − 2ζω·Hv − ω²·Hq: T = Wq·Hqᵀ + Wv·Hvᵀ (+ the δ term, real)
  // over blocks of modes, as matrix products (a fine model's thousand fast modes into
  // tens of channels).
  constexpr int kBlock = 64;
  const int nt = outputs_ * inputs();
  if (!fast_.empty() && nt > 0) {
    Eigen::MatrixXd t = Eigen::MatrixXd::Zero(nt, 2 * nc_);  // row c·inputs + g: [re im] by bin
    Eigen::VectorXd delta = Eigen::VectorXd::Zero(nt);      // Σ_j P_jg·Ca_cj / (M_j·n)
    const int nb = std::min<int>(kBlock, static_cast<int>(fast_.size()));
    Eigen::MatrixXd hq(2 * nc_, nb), hv(2 * nc_, nb), wq(nt, nb), wv(nt, nb);
    for (size_t first = 0; first < fast_.size(); first += kBlock) {
      const int cnt = std::min<int>(kBlock, static_cast<int>(fast_.size() - first));
      for (int jj = 0; jj < cnt; ++jj) {
        const int j = fast_[first + jj];
        impulseSpectra(j, hq.col(jj).data(), hv.col(jj).data());
        for (int c = 0; c < outputs_; ++c) {
          const double cq = p_.out_q(c, j), cv = p_.out_v(c, j), ca = p_.out_a(c, j);
          for (int g = 0; g < inputs(); ++g) {
            const double pj = p_.participation(j, g);
            wq(c * inputs() + g, jj) = pj * (cq - ca * eq_.k(j));
            wv(c * inputs() + g, jj) = pj * (cv - ca * eq_.c(j));
            delta(c * inputs() + g) += pj * ca * eq_.minv(j) / n_;
          }
        }
      }
      t.noalias() += wq.leftCols(cnt) * hq.leftCols(cnt).transpose();
      t.noalias() += wv.leftCols(cnt) * hv.leftCols(cnt).transpose();
    }
    for (int k = 0; k < nt; ++k) {
      for (int b = 0; b < nc_; ++b) {
        tf_[k][b][0] = t(k, 2 * b) + delta(k);
        tf_[k][b][1] = t(k, 2 * b + 1);
      }
    }
  }
}

void Synth::impulseSpectra(int j, double* q, double* v) {
  // Impulse response of the discrete system: h_0 = B1, h_1 = B0 + A·B1, h_{k+1} = A·h_k,
  // truncated at the window length (within a window nothing later is needed); its q
  // into rbuf_, its q̇ into rbuf2_ (one recurrence for both).
  const ModeRecurrence& r = rec_[j];
  Eigen::Vector2d h = r.b1;
  for (int k = p_.window; k < n_; ++k) rbuf_[k] = rbuf2_[k] = 0.0;
  for (int k = 0; k < p_.window; ++k) {
    rbuf_[k] = h(0);
    rbuf2_[k] = h(1);
    h = k == 0 ? Eigen::Vector2d(r.b0 + r.a * r.b1) : Eigen::Vector2d(r.a * h);
  }
  for (int comp = 0; comp < 2; ++comp) {
    fftw_execute_dft_r2c(fwd_.get(), comp == 0 ? rbuf_.get() : rbuf2_.get(), cbuf_.get());  // both fftw_malloc'd: the plan's alignment
    double* out = comp == 0 ? q : v;
    for (int k = 0; k < nc_; ++k) {  // the inverse transform is unnormalized
      out[2 * k] = cbuf_[k][0] / n_;
      out[2 * k + 1] = cbuf_[k][1] / n_;
    }
  }
}

void Synth::compactSlowModes() {
  col_.assign(m_, -1);
  for (size_t c = 0; c < slow_.size(); ++c) col_[slow_[c]] = static_cast<int>(c);
  ms_ = static_cast<int>(slow_.size());
  // The FFT path keeps the window's modal forces; the recurrence needs one sample's.
  f_.setZero(p_.backend == Backend::Fft ? p_.window : 1, ms_);
  // The slow modes' participation (input-major) and equation coefficients in column
  // order, for loops that run over contiguous columns.
  const int ni = inputs();
  pc_.assign(static_cast<size_t>(ni) * ms_, 0.0);
  Eigen::VectorXd w(ms_), z(ms_), mass(ms_);
  for (int c = 0; c < ms_; ++c) {
    const int j = slow_[c];
    for (int g = 0; g < ni; ++g) pc_[static_cast<size_t>(g) * ms_ + c] = p_.participation(j, g);
    w(c) = p_.omega(j);
    z(c) = p_.zeta(j);
    mass(c) = p_.gen_mass(j);
  }
  eqc_ = ModalCoefficients(w, z, mass);
  // The step's kernel: the recurrences' coefficients and the modal equation's, then the
  // participation, in blocks of kLanes columns (zero past the last column).
  xr_.setZero(ms_, 2);
  const int nb = (ms_ + kLanes - 1) / kLanes;
  coef_.assign(static_cast<size_t>(nb) * kStepCoefficients * kLanes, 0.0);
  pb_.assign(static_cast<size_t>(nb) * ni * kLanes, 0.0);
  for (int c = 0; c < ms_; ++c) {
    const ModeRecurrence& r = rec_[slow_[c]];
    const double v[kStepCoefficients] = {r.a(0, 0), r.a(0, 1), r.a(1, 0), r.a(1, 1), r.b0(0), r.b0(1),
                                         r.b1(0),   r.b1(1),   eqc_.minv(c), eqc_.c(c), eqc_.k(c)};
    const size_t b = static_cast<size_t>(c / kLanes), l = static_cast<size_t>(c % kLanes);
    for (int k = 0; k < kStepCoefficients; ++k) coef_[(b * kStepCoefficients + k) * kLanes + l] = v[k];
    for (int g = 0; g < ni; ++g) pb_[(b * ni + g) * kLanes + l] = pc_[static_cast<size_t>(g) * ms_ + c];
  }
}

SynthState Synth::initialState() const {
  SynthState st{0, Eigen::MatrixXd::Zero(2, m_), Eigen::VectorXd::Zero(m_), {}};
  if (!fast_.empty()) st.tail.setZero(p_.window, outputs_);
  return st;
}

namespace {

// f = Σ_g p_g·u_g for ms slow modes (p: inputs × ms, input-major), summed in input order
// from 0 (the same bits as a dot product per mode), over contiguous columns.
void forcesOfSample(int ni, int ms, const double* __restrict p, const double* __restrict u, double* __restrict f) {
  for (int c = 0; c < ms; ++c) f[c] = 0.0;
  for (int g = 0; g < ni; ++g) {
    const double* __restrict pg = p + static_cast<size_t>(g) * ms;
    const double ug = u[g];
    for (int c = 0; c < ms; ++c) f[c] += pg[c] * ug;
  }
}

}  // namespace

void Synth::modalForces(const stream::Chunk& u) {
  for (int i = 0; i < u.rows; ++i)
    forcesOfSample(inputs(), ms_, pc_.data(), &u.data(i, 0), f_.data() + static_cast<size_t>(i) * ms_);
}

void Synth::process(SynthState& st, const stream::Chunk& u, stream::Chunk& out,
                    stream::Chunk* outputs, int every) {
  const int rows = u.rows;
  if (out.columns() < 3 * ms_ || out.capacity() < rows || rows > p_.window)
    throw std::invalid_argument("Synth::process: the output chunk does not fit the window");
  out.first_step = st.step;
  out.rows = rows;
  const double* last_f;  // the slow modes' forces at the window's last sample
  if (p_.backend == Backend::Fft) {
    modalForces(u);
    processFft(st, u, out);
    if (!fast_.empty()) processFast(st, rows, *outputs);
    accelerations(rows, every, out);
    last_f = f_.data() + static_cast<size_t>(rows - 1) * ms_;
  } else {
    last_f = processRecurrence(st, u, out, every);  // the accelerations with the rows
    if (!fast_.empty()) {
      inputSpectra(u);
      processFast(st, rows, *outputs);
    }
  }
  // Carry the last sample's state and force into the next window (its q, q̇ are always written).
  for (int j : slow_) {
    st.x(0, j) = out.data(rows - 1, col_[j]);
    st.x(1, j) = out.data(rows - 1, ms_ + col_[j]);
    st.f(j) = last_f[col_[j]];
  }
  st.step += rows;
}

namespace {

// Four modes' doubles (GCC vector extensions: AVX on the AVX2 clone, two SSE2 halves on
// the baseline; the same IEEE operations lane by lane).
using V4 = double __attribute__((vector_size(4 * sizeof(double))));
[[gnu::always_inline]] inline V4 load4(const double* p) {
  V4 x;
  std::memcpy(&x, p, sizeof x);
  return x;
}
[[gnu::always_inline]] inline void store4(double* p, V4 x) { std::memcpy(p, &x, sizeof x); }

// One mode block's step (V4: four modes; double: one, the partial block's lanes): the
// forces f of the new sample from its ni inputs u (summed in input order from 0, the
// bits of forcesOfSample), then [q v] ← A·[q v] + B0·f0 + B1·f, and with a row the new
// q, q̇ and q̈ (the modal equation under f) written to it. c, p: the block's coefficients
// and participation, lane stride L; row (with Row) the row, of stride m, j the block's
// first mode in it.
template <typename T, bool Row>
[[gnu::always_inline]] inline void stepLanes(int ni, int m, const double* __restrict cb, const double* __restrict pb,
                                             const double* __restrict u, T& q, T& v, const T& f0, T& f,
                                             double* __restrict row, int j) {
  constexpr int L = kLanes;
  auto ld = [](const double* a) {
    if constexpr (std::is_same_v<T, double>) {
      return *a;
    } else {
      return load4(a);
    }
  };
  auto st = [](double* a, const T& x) {
    if constexpr (std::is_same_v<T, double>) {
      *a = x;
    } else {
      store4(a, x);
    }
  };
  f = T{} + 0.0;
  for (int g = 0; g < ni; ++g) f += ld(pb + g * L) * u[g];
  const T qn = ld(cb) * q + ld(cb + L) * v + ld(cb + 4 * L) * f0 + ld(cb + 6 * L) * f;
  const T vn = ld(cb + 2 * L) * q + ld(cb + 3 * L) * v + ld(cb + 5 * L) * f0 + ld(cb + 7 * L) * f;
  q = qn;
  v = vn;
  if (Row) {
    double* r = row + j;
    st(r, qn);
    st(r + m, vn);
    T a;
    ModalCoefficients::acceleration(a, ld(cb + 8 * L), ld(cb + 9 * L), ld(cb + 10 * L), f, qn, vn);
    st(r + 2 * m, a);
  }
}

// Every mode two steps of its exact first-order-hold recurrence, samples u0 then u1, in
// one pass over the modes, so that each block's coefficients are loaded once for both:
// f0 holds the forces of the sample before, and gets those of u1; with a row (r0, r1)
// the sample's q, q̇, q̈ are written to it. Coefficients and participation in blocks of
// kLanes modes (kStepCoefficients per mode, then ni). The operations of each step are
// those of one step alone, so the bits do not depend on the pairing; without FMA
// contraction (-ffp-contract=off) the clones give the same bits as the baseline.
template <bool Row0, bool Row1, bool Two>
[[gnu::always_inline]] inline void stepBody(int ni, int m, const double* __restrict c, const double* __restrict p,
                                            const double* __restrict u0, const double* __restrict u1,
                                            double* __restrict f0, double* __restrict q, double* __restrict v,
                                            double* __restrict r0, double* __restrict r1) {
  constexpr int L = kLanes;
  const int nb = (m + L - 1) / L, full = m / L;
  for (int b = 0; b < full; ++b) {
    const double* cb = c + static_cast<size_t>(b) * kStepCoefficients * L;
    const double* pb = p + static_cast<size_t>(b) * ni * L;
    const int j = b * L;
    V4 x0 = load4(q + j), x1 = load4(v + j), g0 = load4(f0 + j), g1, g2;
    stepLanes<V4, Row0>(ni, m, cb, pb, u0, x0, x1, g0, g1, r0, j);
    if (Two) stepLanes<V4, Row1>(ni, m, cb, pb, u1, x0, x1, g1, g2, r1, j);
    store4(f0 + j, Two ? g2 : g1);
    store4(q + j, x0);
    store4(v + j, x1);
  }
  // The last, partial block lane by lane (the same operations).
  for (int j = full * L; j < m; ++j) {
    const double* cb = c + static_cast<size_t>(nb - 1) * kStepCoefficients * L + (j - full * L);
    const double* pb = p + static_cast<size_t>(nb - 1) * ni * L + (j - full * L);
    double x0 = q[j], x1 = v[j], g1, g2;
    stepLanes<double, Row0>(ni, m, cb, pb, u0, x0, x1, f0[j], g1, r0, j);
    if (Two) stepLanes<double, Row1>(ni, m, cb, pb, u1, x0, x1, g1, g2, r1, j);
    f0[j] = Two ? g2 : g1;
    q[j] = x0;
    v[j] = x1;
  }
}

// Every mode one step (u1 null) or two steps (samples u0, then u1) of its recurrence;
// f0: the forces of the sample before, replaced by those of the last sample stepped;
// r0, r1: the rows to write the samples' q, q̇, q̈ to, or null.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
void stepModes(int ni, int m, const double* __restrict c, const double* __restrict p, const double* __restrict u0,
               const double* __restrict u1, double* __restrict f0, double* __restrict q, double* __restrict v,
               double* __restrict r0, double* __restrict r1) {
  const int k = (r0 ? 1 : 0) + (r1 ? 2 : 0);
  if (!u1) {
    if (r0) {
      stepBody<true, false, false>(ni, m, c, p, u0, u1, f0, q, v, r0, r1);
    } else {
      stepBody<false, false, false>(ni, m, c, p, u0, u1, f0, q, v, r0, r1);
    }
  } else if (k == 3) {
    stepBody<true, true, true>(ni, m, c, p, u0, u1, f0, q, v, r0, r1);
  } else if (k == 2) {
    stepBody<false, true, true>(ni, m, c, p, u0, u1, f0, q, v, r0, r1);
  } else if (k == 1) {
    stepBody<true, false, true>(ni, m, c, p, u0, u1, f0, q, v, r0, r1);
  } else {
    stepBody<false, false, true>(ni, m, c, p, u0, u1, f0, q, v, r0, r1);
  }
}

}  // namespace

const double* Synth::processRecurrence(SynthState& st, const stream::Chunk& u, stream::Chunk& out, int every) {
  // The slow modes by column: column c is mode slow_[c], its q, q̇ at c, ms_ + c (the
  // recurrence backend: every mode, column(j) = j). Sample by sample (the chunks are
  // row-major): the modes' forces at the next sample, then every mode one step, the
  // row written with it if asked for; the forces of one sample kept.
  const int ms = ms_, ni = inputs(), rows = u.rows;
  if (ms == 0) return nullptr;  // every mode in the transfer functions: nothing to step
  double* f0 = f_.data();
  forcesOfSample(ni, ms, pc_.data(), &u.data(0, 0), f0);
  // The first sample: at rest at the start of the run, else one step from the carry.
  for (int c = 0; c < ms; ++c) {
    const int j = slow_[c];
    const ModeRecurrence& r = rec_[j];
    const Eigen::Vector2d x = st.step > 0 ? Eigen::Vector2d(r.a * st.x.col(j) + r.b0 * st.f(j) + r.b1 * f0[c])
                                          : Eigen::Vector2d::Zero();
    xr_.row(c) = x.transpose();
  }
  double* q = xr_.data();  // xr_ is ms × 2 column-major: the q's, then the q̇'s
  double* v = q + ms;
  int next = out.firstRowOf(every);  // the next row asked for
  if (next == 0 || rows == 1) {
    double* row = &out.data(0, 0);
    for (int c = 0; c < ms; ++c) {
      row[c] = q[c];
      row[ms + c] = v[c];
    }
    if (next == 0) {
      eqc_.accelerations(ms, f0, q, v, row + 2 * ms);
      next += every;
    }
  }
  // Two samples at a time (one if one is left). The rows asked for get q̈ too; the last
  // row (the carry) only needs q and q̇, which the step's row gives with them.
  auto rowOf = [&](int i) -> double* {
    const bool asked = i == next, write = asked || i + 1 == rows;
    if (asked) next += every;
    return write ? &out.data(i, 0) : nullptr;
  };
  for (int i = 1; i < rows; i += 2) {
    const bool two = i + 1 < rows;
    double* r0 = rowOf(i);
    double* r1 = two ? rowOf(i + 1) : nullptr;
    stepModes(ni, ms, coef_.data(), pb_.data(), &u.data(i, 0), two ? &u.data(i + 1, 0) : nullptr, f0, q, v, r0, r1);
  }
  return f0;
}

void Synth::inputSpectra(const stream::Chunk& u) {
  // Spectra of the window's input forces, zero-padded to n_.
  for (int g = 0; g < inputs(); ++g) {
    for (int i = 0; i < u.rows; ++i) rbuf_[i] = u.data(i, g);
    for (int i = u.rows; i < n_; ++i) rbuf_[i] = 0.0;
    fftw_execute_dft_r2c(fwd_.get(), rbuf_.get(), uspec_[g].get());
  }
}

void Synth::processFft(SynthState& st, const stream::Chunk& u, stream::Chunk& out) {
  const int rows = u.rows;
  const int ni = inputs();
  inputSpectra(u);
  for (int j : slow_) {
    const ModeRecurrence& r = rec_[j];
    // Free response starts from x̃: x_k = A^k·x̃ + (h * f)_k within the window.
    const Eigen::Vector2d x0 = st.step > 0 ? Eigen::Vector2d(r.a * st.x.col(j) + r.b0 * st.f(j))
                                           : Eigen::Vector2d(-r.b1 * f_(0, col_[j]));
    for (int comp = 0; comp < 2; ++comp) {
      // Zero-state response: modal force spectrum times the response spectrum.
      const fftw_complex* h = comp == 0 ? hq_[j].get() : hv_[j].get();
      for (int k = 0; k < nc_; ++k) {
        double fr = 0.0, fi = 0.0;
        for (int g = 0; g < ni; ++g) {
          fr += p_.participation(j, g) * uspec_[g][k][0];
          fi += p_.participation(j, g) * uspec_[g][k][1];
        }
        cbuf_[k][0] = h[k][0] * fr - h[k][1] * fi;
        cbuf_[k][1] = h[k][0] * fi + h[k][1] * fr;
      }
      fftw_execute_dft_c2r(inv_.get(), cbuf_.get(), rbuf_.get());
      Eigen::Vector2d xf = x0;
      const int col = comp * ms_ + col_[j];
      for (int i = 0; i < rows; ++i) {
        out.data(i, col) = rbuf_[i] + xf(comp);
        xf = r.a * xf;
      }
    }
  }
}

void Synth::processFast(SynthState& st, int rows, stream::Chunk& outputs) {
  const int ni = inputs(), L = p_.window;
  outputs.first_step = st.step;
  outputs.rows = rows;
  for (int c = 0; c < outputs_; ++c) {
    // Y_c = Σ_g T_cg·U_g, back to time: this window's forces' whole response (2L−1).
    for (int b = 0; b < nc_; ++b) {
      double yr = 0.0, yi = 0.0;
      for (int g = 0; g < ni; ++g) {
        const fftw_complex& t = tf_[c * ni + g][b];
        const fftw_complex& x = uspec_[g][b];
        yr += t[0] * x[0] - t[1] * x[1];
        yi += t[0] * x[1] + t[1] * x[0];
      }
      cbuf_[b][0] = yr;
      cbuf_[b][1] = yi;
    }
    fftw_execute_dft_c2r(inv_.get(), cbuf_.get(), rbuf_.get());
    // Overlap-add: earlier windows' tail plus this one; keep what falls beyond.
    for (int i = 0; i < rows; ++i) outputs.data(i, c) = rbuf_[i] + st.tail(i, c);
    for (int i = 0; i < L; ++i) {
      const double older = i + rows < L ? st.tail(i + rows, c) : 0.0;
      st.tail(i, c) = older + (rows + i < n_ ? rbuf_[rows + i] : 0.0);
    }
  }
}

void Synth::accelerations(int rows, int every, stream::Chunk& out) const {
  if (ms_ == 0) return;  // every mode in the transfer functions: no columns
  for (int i = out.firstRowOf(every); i < rows; i += every) {
    double* q = &out.data(i, 0);
    const double* f = f_.data() + static_cast<size_t>(i) * ms_;
    eqc_.accelerations(ms_, f, q, q + ms_, q + 2 * ms_);
  }
}

}  // namespace taxidyn::synth
