#include "taxidyn/synth/interval_response.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "taxidyn/common/vecmath.hpp"

namespace taxidyn::synth {

namespace {

// Inside the interval, with s = τ/h ∈ [0, 1] and the force per mass a0 + a1·τ:
//   q(τ) = Σ_k d_k s^k,  d_k = c_k h^k (Taylor coefficients of q in τ, scaled),
// from the ODE q̈ + 2σq̇ + ω²q = a0 + a1·τ, coefficient of τ^k:
//   (k+2)(k+1) c_{k+2} + 2σ(k+1) c_{k+1} + ω² c_k = a0·[k = 0] + a1·[k = 1],
// that is, with u = σh and w2 = (ωh)²,
//   d_0 = q0, d_1 = q̇0·h, d_2 = (a0h² − 2u·d_1 − w2·d_0)/2,
//   d_3 = (a1h³ − 4u·d_2 − w2·d_1)/6,
//   d_{k+2} = −(2u(k+1)·d_{k+1} + w2·d_k)/((k+2)(k+1)), k ≥ 2.
// The roots of an underdamped mode have |λ| = ω, so |d_k| ≲ amplitude·(ωh)^k/k!: the
// truncation after N terms is below (ωh)^N/N! of the amplitude. The sum of the terms'
// magnitudes is at most ~e^{ωh} times the result (round-off ≤ ~e²·ε at ωh = 2). Nothing
// cancels as ωh → 0: the rigid mode (ω = 0) gives d_2 = a0h²/2, d_3 = a1h³/6 and zeros.
int seriesDegree(double wh_max) {
  // Smallest k with wh^k/k! ≤ 2^-60, plus one term of margin; at least 3 (rigid modes).
  double term = 1.0;
  int k = 0;
  while (term > 0x1p-60 && k < 200) {
    ++k;
    term *= wh_max / k;
  }
  return std::max(3, k + 1);
}

void invalid(const std::string& what) { throw std::invalid_argument("IntervalResponse: " + what); }

// Σ_i a_i·x_i + b_i·y_i over n terms (b, y may be null: Σ a_i·x_i), in four partial
// sums (term i in sum i mod 4: a thousand modes' sum is otherwise one chain of
// additions), as four lanes. Built for AVX2 and the baseline without FMA contraction
// (the file's flags): the same bits on either.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
double dotPair(int n, const double* __restrict a, const double* __restrict x, const double* __restrict b,
               const double* __restrict y) {
  double s[4] = {0, 0, 0, 0};
  int i = 0;
  if (b) {
    for (; i + 4 <= n; i += 4)
      for (int l = 0; l < 4; ++l) s[l] += a[i + l] * x[i + l] + b[i + l] * y[i + l];
    for (; i < n; ++i) s[i & 3] += a[i] * x[i] + b[i] * y[i];
  } else {
    for (; i + 4 <= n; i += 4)
      for (int l = 0; l < 4; ++l) s[l] += a[i + l] * x[i + l];
    for (; i < n; ++i) s[i & 3] += a[i] * x[i];
  }
  return (s[0] + s[1]) + (s[2] + s[3]);
}

}  // namespace

IntervalResponse::IntervalResponse(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta,
                                   const Eigen::VectorXd& gen_mass, const Eigen::MatrixXd& out_rows, double h)
    : m_(static_cast<int>(omega.size())), r_(static_cast<int>(out_rows.rows())), h_(h) {
  if (!(h > 0.0) || !std::isfinite(h)) invalid("the interval h must be positive and finite");
  if (zeta.size() != m_ || gen_mass.size() != m_)
    invalid("omega, zeta and gen_mass must have one entry per mode");
  if (out_rows.cols() != m_ && !(m_ == 0 && out_rows.size() == 0))
    invalid("out_rows must have one column per mode (" + std::to_string(m_) + "), has " +
            std::to_string(out_rows.cols()));
  if (!out_rows.allFinite()) invalid("out_rows must be finite");
  omega_ = omega;
  sigma_.resize(m_);
  minv_.resize(m_);
  double wh_max = 0.0;
  for (int j = 0; j < m_; ++j) {
    const double w = omega(j), z = zeta(j), M = gen_mass(j);
    if (!(w >= 0.0) || !std::isfinite(w)) invalid("mode " + std::to_string(j) + ": omega must be ≥ 0 and finite");
    if (!(M > 0.0) || !std::isfinite(M)) invalid("mode " + std::to_string(j) + ": gen_mass must be > 0 and finite");
    if (!(z >= 0.0 && z < 1.0))
      invalid("mode " + std::to_string(j) + ": zeta = " + std::to_string(z) +
              " not handled: only underdamped modes, 0 ≤ zeta < 1 (critically and over-damped modes are refused)");
    sigma_(j) = w == 0.0 ? 0.0 : z * w;
    minv_(j) = 1.0 / M;
    const double wh = w * h;
    if (wh <= kSeriesMax) {
      ser_.push_back(j);
      wh_max = std::max(wh_max, wh);
    } else {
      trig_.push_back(j);
    }
  }
  nser_ = seriesDegree(wh_max);
  const int ms = static_cast<int>(ser_.size()), mt = static_cast<int>(trig_.size());
  csr_.resize(static_cast<size_t>(ms) * r_);
  su2_.resize(ms);
  sw2_.resize(ms);
  a0h2_.resize(ms);
  a1h3_.resize(ms);
  for (int i = 0; i < ms; ++i) {
    const int j = ser_[i];
    for (int r = 0; r < r_; ++r) csr_[static_cast<size_t>(r) * ms + i] = out_rows(r, j);
    su2_[i] = 2.0 * sigma_(j) * h;
    sw2_[i] = (omega(j) * h) * (omega(j) * h);
  }
  coef_.assign(static_cast<size_t>(ms) * (nser_ + 1), 0.0);
  pq_.assign(static_cast<size_t>(nser_ + 1) * r_, 0.0);
  pv_.assign(static_cast<size_t>(nser_) * r_, 0.0);
  for (std::vector<double>* v : {&tsig_, &twd_, &tp_, &tq_, &ta_, &tb_, &tpd_, &tqd_, &tiw2_, &tiwd_, &ea_, &eb_, &ec_, &es_})
    v->assign(mt, 0.0);
  for (std::vector<double>* v : {&ctr_, &cp_, &cq_, &cpd_, &cqd_}) v->assign(static_cast<size_t>(mt) * r_, 0.0);
  for (int i = 0; i < mt; ++i) {
    const int j = trig_[i];
    tsig_[i] = sigma_(j);
    twd_[i] = omega(j) * std::sqrt((1.0 - zeta(j)) * (1.0 + zeta(j)));
    tiw2_[i] = 1.0 / (omega(j) * omega(j));
    tiwd_[i] = 1.0 / twd_[i];
    for (int r = 0; r < r_; ++r) ctr_[static_cast<size_t>(r) * mt + i] = out_rows(r, j);
  }
}

void IntervalResponse::begin(const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::Ref<const Eigen::VectorXd>& f0,
                             const Eigen::Ref<const Eigen::VectorXd>& f1) {
  if (x.rows() != 2 || x.cols() != m_ || f0.size() != m_ || f1.size() != m_)
    invalid("begin: x must be 2 × modes and f0, f1 one force per mode");
  const int R = r_, N = nser_;
  const double h = h_, ih = 1.0 / h;
  // Series modes: the scaled Taylor coefficients, k by k for all modes at once (the
  // recurrence is serial in k: across modes it vectorizes and hides the latency), then
  // their sums weighted by C.
  const int ms = static_cast<int>(ser_.size());
  double* d = coef_.data();  // d[k·ms + i]
  for (int i = 0; i < ms; ++i) {
    const int j = ser_[i];
    const double hm = h * h * minv_(j);
    d[i] = x(0, j);
    d[ms + i] = x(1, j) * h;
    a0h2_[i] = f0(j) * hm;            // a0·h²
    a1h3_[i] = (f1(j) - f0(j)) * hm;  // a1·h³ = (Δf/(M h))·h³
  }
  {
    double *d0 = d, *d1 = d + ms, *d2 = d + 2 * ms, *d3 = d + 3 * ms;
    const double *u2 = su2_.data(), *w2 = sw2_.data(), *b0 = a0h2_.data(), *b1 = a1h3_.data();
    for (int i = 0; i < ms; ++i) {
      d2[i] = 0.5 * (b0[i] - u2[i] * d1[i] - w2[i] * d0[i]);
      d3[i] = (b1[i] - 2.0 * u2[i] * d2[i] - w2[i] * d1[i]) * (1.0 / 6.0);
    }
  }
  for (int k = 2; k + 2 <= N; ++k) {
    const double* dk = d + static_cast<size_t>(k) * ms;
    const double* dk1 = dk + ms;
    double* dk2 = d + static_cast<size_t>(k + 2) * ms;
    const double *u2 = su2_.data(), *w2 = sw2_.data();
    const double kp1 = k + 1, inv = 1.0 / static_cast<double>((k + 2) * (k + 1));
    for (int i = 0; i < ms; ++i) dk2[i] = -(u2[i] * kp1 * dk1[i] + w2[i] * dk[i]) * inv;
  }
  for (int k = 0; k <= N; ++k) {
    const double* dk = d + static_cast<size_t>(k) * ms;
    for (int r = 0; r < R; ++r) {
      const double* c = csr_.data() + static_cast<size_t>(r) * ms;
      double acc = 0.0;
      for (int i = 0; i < ms; ++i) acc += c[i] * dk[i];
      pq_[static_cast<size_t>(k) * R + r] = acc;
    }
  }
  // h·ẏ in s: Σ k d_k s^{k−1}.
  for (int k = 1; k <= N; ++k)
    for (int r = 0; r < R; ++r) pv_[static_cast<size_t>(k - 1) * R + r] = k * pq_[static_cast<size_t>(k) * R + r];
  // Trigonometric modes: q = e^{−στ}(P cos ω_dτ + Q sin ω_dτ) + α + β·τ with the ramp's
  // particular solution β = a1/ω², α = (a0 − 2σβ)/ω² (i.e. a/k − b·c/k² per force), and
  // P = q0 − α, Q = (q̇0 − β + σP)/ω_d.
  const int mt = static_cast<int>(trig_.size());
  for (int i = 0; i < mt; ++i) {
    const int j = trig_[i];
    const double sg = tsig_[i], wd = twd_[i];
    const double a0 = f0(j) * minv_(j), a1 = (f1(j) - f0(j)) * minv_(j) * ih;
    const double be = a1 * tiw2_[i], al = (a0 - 2.0 * sg * be) * tiw2_[i];
    const double p = x(0, j) - al, q = (x(1, j) - be + sg * p) * tiwd_[i];
    tp_[i] = p;
    tq_[i] = q;
    ta_[i] = al;
    tb_[i] = be;
    tpd_[i] = -sg * p + wd * q;
    tqd_[i] = -sg * q - wd * p;
  }
  // Their products with the output rows (output by output, over contiguous modes), and
  // α + β·τ summed into the series' first two coefficients.
  for (int r = 0; r < R; ++r) {
    const size_t o = static_cast<size_t>(r) * mt;
    const double* c = ctr_.data() + o;
    for (int i = 0; i < mt; ++i) {
      cp_[o + i] = c[i] * tp_[i];
      cq_[o + i] = c[i] * tq_[i];
      cpd_[o + i] = c[i] * tpd_[i];
      cqd_[o + i] = c[i] * tqd_[i];
    }
    const double sa = dotPair(mt, c, ta_.data(), nullptr, nullptr), sb = dotPair(mt, c, tb_.data(), nullptr, nullptr);
    pq_[r] += sa;                                  // α: constant in s
    pq_[static_cast<size_t>(R) + r] += sb * h;     // β·τ = β·h·s
    pv_[r] += sb * h;                              // h·β
  }
}

void IntervalResponse::eval(double tau, double* y, double* ydot) const {
  const int R = r_, N = nser_;
  const double s = tau / h_;
  const double* pq = pq_.data();
  const double* pv = pv_.data();
  // Horner in s² on the even and the odd coefficients: independent chains (half the
  // latency of one Horner chain; the polynomials' degree is ~25).
  const double s2 = s * s;
  const int ne = N & ~1, no = (N - 1) | 1;  // highest even / odd power of y's polynomial
  const int me = (N - 1) & ~1, mo = N - 1 < 1 ? -1 : ((N - 2) | 1);  // of ẏ's (degree N − 1)
  for (int r = 0; r < R; ++r) {
    double e = pq[static_cast<size_t>(ne) * R + r], o = no <= N ? pq[static_cast<size_t>(no) * R + r] : 0.0;
    for (int k = ne - 2; k >= 0; k -= 2) e = e * s2 + pq[static_cast<size_t>(k) * R + r];
    for (int k = no - 2; k >= 1; k -= 2) o = o * s2 + pq[static_cast<size_t>(k) * R + r];
    y[r] = e + s * o;
  }
  if (ydot) {
    const double ih = 1.0 / h_;
    for (int r = 0; r < R; ++r) {
      double e = pv[static_cast<size_t>(me) * R + r], o = mo >= 1 ? pv[static_cast<size_t>(mo) * R + r] : 0.0;
      for (int k = me - 2; k >= 0; k -= 2) e = e * s2 + pv[static_cast<size_t>(k) * R + r];
      for (int k = mo - 2; k >= 1; k -= 2) o = o * s2 + pv[static_cast<size_t>(k) * R + r];
      ydot[r] = (e + s * o) * ih;
    }
  }
  const int mt = static_cast<int>(trig_.size());
  if (mt == 0) return;
  phasors(tau);
  for (int r = 0; r < R; ++r) {
    const size_t o = static_cast<size_t>(r) * mt;
    y[r] += dotPair(mt, cp_.data() + o, ec_.data(), cq_.data() + o, es_.data());
    if (ydot) ydot[r] += dotPair(mt, cpd_.data() + o, ec_.data(), cqd_.data() + o, es_.data());
  }
}

void IntervalResponse::phasors(double tau) const {
  const int mt = static_cast<int>(trig_.size());
  for (int i = 0; i < mt; ++i) {
    ea_[i] = -tsig_[i] * tau;
    eb_[i] = twd_[i] * tau;
  }
  vm::expCosSin(ea_.data(), eb_.data(), ec_.data(), es_.data(), mt);
}

void IntervalResponse::state(double tau, Eigen::Ref<Eigen::MatrixXd> x) const {
  if (x.rows() != 2 || x.cols() != m_) invalid("state: x must be 2 × modes");
  const int N = nser_;
  const double s = tau / h_, ih = 1.0 / h_;
  const size_t ms = ser_.size();
  for (size_t i = 0; i < ms; ++i) {
    const double* d = coef_.data() + i;  // d[k·ms]
    double q = d[N * ms], v = N * d[N * ms];
    for (int k = N - 1; k >= 1; --k) {
      q = q * s + d[k * ms];
      v = v * s + k * d[k * ms];
    }
    q = q * s + d[0];
    x(0, ser_[i]) = q;
    x(1, ser_[i]) = v * ih;
  }
  phasors(tau);
  for (size_t i = 0; i < trig_.size(); ++i) {
    const double ec = ec_[i], es = es_[i];
    x(0, trig_[i]) = tp_[i] * ec + tq_[i] * es + ta_[i] + tb_[i] * tau;
    x(1, trig_[i]) = tpd_[i] * ec + tqd_[i] * es + tb_[i];
  }
}

}  // namespace taxidyn::synth
