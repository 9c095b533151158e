#include "taxidyn/synth/interval_response.hpp"

#include <algorithm>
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
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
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
                                   const Eigen::VectorXd& gen_mass, const Eigen::MatrixXd& out_rows, double h,
                                   const Eigen::MatrixXd& participation, double series_max)
    : m_(static_cast<int>(omega.size())), r_(static_cast<int>(out_rows.rows())), h_(h) {
  if (!(series_max >= 0.0 && series_max <= kSeriesLimit)) invalid("series_max must be in [0, kSeriesLimit]");
  if (!(h > 0.0) || !std::isfinite(h)) invalid("the interval h must be positive and finite");
  if (zeta.size() != m_ || gen_mass.size() != m_)
    invalid("omega, zeta and gen_mass must have one entry per mode");
  if (out_rows.cols() != m_ && !(m_ == 0 && out_rows.size() == 0))
    invalid("out_rows must have one column per mode (" + std::to_string(m_) + "), has " +
            std::to_string(out_rows.cols()));
  if (!out_rows.allFinite()) invalid("out_rows must be finite");
  if (participation.size() > 0 && participation.rows() != m_)
    invalid("participation must have one row per mode (" + std::to_string(m_) + "), has " +
            std::to_string(participation.rows()));
  if (!participation.allFinite()) invalid("participation must be finite");
  part_ = participation.size() > 0 ? participation : Eigen::MatrixXd(m_, 0);
  omega_ = omega;
  sigma_.resize(m_);
  minv_.resize(m_);
  std::vector<int> deg(m_, 0);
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
    if (wh <= series_max || w == 0.0) {
      ser_.push_back(j);
      deg[j] = seriesDegree(wh);
    } else {
      trig_.push_back(j);
    }
  }
  // Series modes by degree, highest first (ties in mode order): the modes of degree ≥ k
  // are a prefix.
  std::stable_sort(ser_.begin(), ser_.end(), [&](int a, int b) { return deg[a] > deg[b]; });
  const int ms = static_cast<int>(ser_.size()), mt = static_cast<int>(trig_.size()), R = r_;
  const int ni = static_cast<int>(part_.cols());
  nser_ = ms > 0 ? deg[ser_[0]] : 3;
  const int N = nser_;
  // Per series mode (by position i) its coefficients k ≤ N_i at moff_[i] + k.
  sdeg_.assign(ms, 0);
  moff_.assign(ms + 1, 0);
  for (int i = 0; i < ms; ++i) {
    sdeg_[i] = deg[ser_[i]];
    moff_[i + 1] = moff_[i] + sdeg_[i] + 1;
  }
  const size_t terms = static_cast<size_t>(moff_[ms]);
  for (std::vector<double>* v : {&wq_, &wv_, &wf0_, &wf1_}) v->assign(terms * R, 0.0);
  abcd_.assign(terms * 4, 0.0);
  uf0_.assign(static_cast<size_t>(N + 1) * R * ni, 0.0);
  uf1_.assign(static_cast<size_t>(N + 1) * R * ni, 0.0);
  // A, B, C, D of each mode: the recurrence of the coefficients (below) run on unit
  // initial values, one at a time.
  std::vector<double> d(static_cast<size_t>(N + 1));
  for (int i = 0; i < ms; ++i) {
    const int j = ser_[i], Ni = deg[j];
    const double u2 = 2.0 * sigma_(j) * h, w2 = (omega(j) * h) * (omega(j) * h), hm = h * h * minv_(j);
    for (int c = 0; c < 4; ++c) {
      // d_0 = q0, d_1 = q̇0·h, d_2 = (a0h² − 2u·d_1 − w2·d_0)/2, d_3 = (a1h³ − 4u·d_2 − w2·d_1)/6,
      // d_{k+2} = −(2u(k+1)·d_{k+1} + w2·d_k)/((k+2)(k+1)) (u = σh, w2 = (ωh)²).
      const double q0 = c == 0, v0 = c == 1, b0 = c == 2, b1 = c == 3;
      d[0] = q0;
      d[1] = v0;
      d[2] = 0.5 * (b0 - u2 * d[1] - w2 * d[0]);
      d[3] = (b1 - 2.0 * u2 * d[2] - w2 * d[1]) * (1.0 / 6.0);
      for (int k = 2; k + 2 <= Ni; ++k)
        d[k + 2] = -(u2 * (k + 1) * d[k + 1] + w2 * d[k]) / static_cast<double>((k + 2) * (k + 1));
      std::vector<double>& wt = c == 0 ? wq_ : c == 1 ? wv_ : c == 2 ? wf0_ : wf1_;
      for (int k = 0; k <= Ni; ++k) {
        const size_t at = static_cast<size_t>(moff_[i]) + k;
        abcd_[4 * at + c] = d[k];
        for (int r = 0; r < R; ++r) {
          const double cd = out_rows(r, j) * d[k];
          wt[at * R + r] = cd;
          // Per input: the forces are part·u, times h²/M in a0h², a1h³.
          if (c >= 2) {
            std::vector<double>& uf = c == 2 ? uf0_ : uf1_;
            for (int g = 0; g < ni; ++g)
              uf[(static_cast<size_t>(k) * R + r) * ni + g] += cd * hm * part_(j, g);
          }
        }
      }
    }
  }
  for (std::vector<double>* v : {&sq_, &sv_, &sa0_, &sa1_}) v->assign(ms, 0.0);
  u0_.assign(ni, 0.0);
  du_.assign(ni, 0.0);
  pq_.assign(static_cast<size_t>(N + 1) * R, 0.0);
  pv_.assign(static_cast<size_t>(N) * R, 0.0);

  for (std::vector<double>* v : {&tsig_, &twd_, &tp_, &tq_, &ta_, &tb_, &tpd_, &tqd_, &tiw2_, &tiwd_, &ea_, &eb_, &ec_, &es_,
                                 &tf0_, &tf1_})
    v->assign(mt, 0.0);
  for (std::vector<double>* v : {&ctr_, &cp_, &cq_, &cpd_, &cqd_}) v->assign(static_cast<size_t>(mt) * R, 0.0);
  for (int i = 0; i < mt; ++i) {
    const int j = trig_[i];
    tsig_[i] = sigma_(j);
    twd_[i] = omega(j) * std::sqrt((1.0 - zeta(j)) * (1.0 + zeta(j)));
    tiw2_[i] = 1.0 / (omega(j) * omega(j));
    tiwd_[i] = 1.0 / twd_[i];
    for (int r = 0; r < R; ++r) ctr_[static_cast<size_t>(r) * mt + i] = out_rows(r, j);
  }
}

namespace {

// pq[l] = Σ_i a_i·wa_i[l] + b_i·wb_i[l] over the modes i, l < their length (n_i + 1)·R:
// mode by mode over its contiguous block (the coefficients of all outputs), the longest
// first so that pq is set by the first. Built for AVX2 and the baseline without FMA
// contraction (the file's flags): the same bits on either.
#if defined(__x86_64__) && !defined(TAXIDYN_NO_CLONES)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
void weightedBlocks(int modes, const int* __restrict off, int R, const double* __restrict wa,
                    const double* __restrict a, const double* __restrict wb, const double* __restrict b,
                    double* __restrict pq, bool add) {
  for (int i = 0; i < modes; ++i) {
    const size_t o = static_cast<size_t>(off[i]) * R;
    const int len = (off[i + 1] - off[i]) * R;
    const double ai = a[i], bi = b[i];
    const double* __restrict pa = wa + o;
    const double* __restrict pb = wb + o;
    if (i == 0 && !add) {
      for (int l = 0; l < len; ++l) pq[l] = ai * pa[l] + bi * pb[l];
    } else {
      for (int l = 0; l < len; ++l) pq[l] += ai * pa[l] + bi * pb[l];
    }
  }
}

}  // namespace

void IntervalResponse::beginSeries(const double* x) {
  const int ms = static_cast<int>(ser_.size());
  for (int i = 0; i < ms; ++i) {
    const int j = ser_[i];
    sq_[i] = x[2 * j];
    sv_[i] = x[2 * j + 1] * h_;
  }
  if (ms == 0) {
    std::fill(pq_.begin(), pq_.end(), 0.0);
    return;
  }
  // The first (longest) mode's block covers every coefficient.
  weightedBlocks(ms, moff_.data(), r_, wq_.data(), sq_.data(), wv_.data(), sv_.data(), pq_.data(), false);
}

void IntervalResponse::beginTrig(const double* x, const double* f0, const double* f1) {
  // Trigonometric modes: q = e^{−στ}(P cos ω_dτ + Q sin ω_dτ) + α + β·τ with the ramp's
  // particular solution β = a1/ω², α = (a0 − 2σβ)/ω² (i.e. a/k − b·c/k² per force), and
  // P = q0 − α, Q = (q̇0 − β + σP)/ω_d.
  const int R = r_, mt = static_cast<int>(trig_.size());
  const double h = h_, ih = 1.0 / h;
  for (int i = 0; i < mt; ++i) {
    const int j = trig_[i];
    const double sg = tsig_[i], wd = twd_[i];
    const double a0 = f0[i] * minv_(j), a1 = (f1[i] - f0[i]) * minv_(j) * ih;
    const double be = a1 * tiw2_[i], al = (a0 - 2.0 * sg * be) * tiw2_[i];
    const double p = x[2 * j] - al, q = (x[2 * j + 1] - be + sg * p) * tiwd_[i];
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
    pq_[r] += sa;                                // α: constant in s
    pq_[static_cast<size_t>(R) + r] += sb * h;   // β·τ = β·h·s
  }
}

void IntervalResponse::finishBegin() {
  // h·ẏ in s: Σ k d_k s^{k−1}.
  const int R = r_, N = nser_;
  for (int k = 1; k <= N; ++k)
    for (int r = 0; r < R; ++r) pv_[static_cast<size_t>(k - 1) * R + r] = k * pq_[static_cast<size_t>(k) * R + r];
}

void IntervalResponse::begin(const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::Ref<const Eigen::VectorXd>& f0,
                             const Eigen::Ref<const Eigen::VectorXd>& f1) {
  if (x.rows() != 2 || x.cols() != m_ || f0.size() != m_ || f1.size() != m_)
    invalid("begin: x must be 2 × modes and f0, f1 one force per mode");
  const int R = r_, ms = static_cast<int>(ser_.size()), mt = static_cast<int>(trig_.size());
  if (x.outerStride() != 2) invalid("begin: x must be a plain 2 × modes matrix");
  beginSeries(x.data());
  // The series modes' forces, mode by mode.
  const double h2 = h_ * h_;
  for (int i = 0; i < ms; ++i) {
    const int j = ser_[i];
    const double hm = h2 * minv_(j);
    sa0_[i] = f0(j) * hm;
    sa1_[i] = (f1(j) - f0(j)) * hm;
  }
  weightedBlocks(ms, moff_.data(), R, wf0_.data(), sa0_.data(), wf1_.data(), sa1_.data(), pq_.data(), true);
  from_inputs_ = false;
  for (int i = 0; i < mt; ++i) {
    tf0_[i] = f0(trig_[i]);
    tf1_[i] = f1(trig_[i]);
  }
  beginTrig(x.data(), tf0_.data(), tf1_.data());
  finishBegin();
}

void IntervalResponse::beginInputs(const double* x, const double* u0, const double* u1) {
  const int R = r_, N = nser_, ni = inputs(), mt = static_cast<int>(trig_.size());
  beginSeries(x);
  for (int g = 0; g < ni; ++g) {
    u0_[g] = u0[g];
    du_[g] = u1[g] - u0[g];
  }
  for (int k = 0; k <= N; ++k) {
    for (int r = 0; r < R; ++r) {
      const size_t o = (static_cast<size_t>(k) * R + r) * ni;
      double acc = 0.0;
      for (int g = 0; g < ni; ++g) acc += uf0_[o + g] * u0_[g] + uf1_[o + g] * du_[g];
      pq_[static_cast<size_t>(k) * R + r] += acc;
    }
  }
  from_inputs_ = true;
  for (int i = 0; i < mt; ++i) {
    const int j = trig_[i];
    double a = 0.0, b = 0.0;
    for (int g = 0; g < ni; ++g) {
      a += part_(j, g) * u0[g];
      b += part_(j, g) * u1[g];
    }
    tf0_[i] = a;
    tf1_[i] = b;
  }
  beginTrig(x, tf0_.data(), tf1_.data());
  finishBegin();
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
  const double s = tau / h_, ih = 1.0 / h_, h2 = h_ * h_;
  const int ms = static_cast<int>(ser_.size()), ni = inputs();
  for (int i = 0; i < ms; ++i) {
    const int j = ser_[i];
    double a0 = sa0_[i], a1 = sa1_[i];
    if (from_inputs_) {
      double f = 0.0, df = 0.0;
      for (int g = 0; g < ni; ++g) {
        f += part_(j, g) * u0_[g];
        df += part_(j, g) * du_[g];
      }
      a0 = f * h2 * minv_(j);
      a1 = df * h2 * minv_(j);
    }
    // d_k of this mode, k ≤ its degree, by Horner from the top.
    const int Ni = sdeg_[i];
    auto dk = [&](int k) {
      const double* w = abcd_.data() + 4 * (static_cast<size_t>(moff_[i]) + k);
      return w[0] * sq_[i] + w[1] * sv_[i] + w[2] * a0 + w[3] * a1;
    };
    double q = dk(Ni), v = Ni * q;
    for (int k = Ni - 1; k >= 1; --k) {
      const double d = dk(k);
      q = q * s + d;
      v = v * s + k * d;
    }
    q = q * s + dk(0);
    x(0, j) = q;
    x(1, j) = v * ih;
  }
  phasors(tau);
  for (size_t i = 0; i < trig_.size(); ++i) {
    const double ec = ec_[i], es = es_[i];
    x(0, trig_[i]) = tp_[i] * ec + tq_[i] * es + ta_[i] + tb_[i] * tau;
    x(1, trig_[i]) = tpd_[i] * ec + tqd_[i] * es + tb_[i];
  }
}

}  // namespace taxidyn::synth
