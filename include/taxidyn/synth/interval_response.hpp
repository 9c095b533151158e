#pragma once
// The exact response of linear modes inside one sample interval, at any time in it
// (issue 15, the iterative hybrid): for M·q̈ + 2ζωM·q̇ + ω²M·q = f(t) with f linear on
// [t_n, t_n + h] (first-order hold), the outputs y(τ) = Σ_j C_rj·q_j(t_n + τ) and their
// rates ẏ(τ) = Σ_j C_rj·q̇_j(t_n + τ), τ ∈ [0, h], in closed form: what the adaptive
// time history needs at every right-hand-side evaluation (the gear attachment motion of
// the modes it does not integrate). The state at τ = h is discretize()'s recurrence.
//
// Per interval, begin() does everything that does not depend on τ; eval() then costs
//  - nothing per mode for the modes with ω·h ≤ series_max (default kSeriesMax; rigid
//    modes included): their
//    exact response over the interval is an entire function of τ whose Taylor series,
//    from the ODE's own recurrence, is summed to round-off (each mode to its own degree,
//    set by its ω·h). The coefficients are linear in the interval's initial state and
//    held forces, and the ODE's are fixed: the constructor tabulates, per mode, each
//    coefficient's weights of q0, q̇0 and the two forces times the output rows (and,
//    given the participation, summed per input), so that begin() is a weighted sum of
//    the modes' states and eval() one polynomial per output (degree seriesOrder(), ~25).
//    No (1 − cos)/ω² cancellation: small ω·τ loses nothing.
//  - one exp and one sincos per mode for the others (ω·h > series_max), vectorized
//    across the modes (vm::expCosSin):
//    q = e^{−ζωτ}(P cos ω_dτ + Q sin ω_dτ) + α + β·τ, where the particular solution's
//    α, β ≤ the interval's scale / (ω·h)² cancel nothing at these ω·h.
// eval() does not allocate (all buffers are sized in the constructor) and is const.
#include <Eigen/Dense>
#include <vector>

namespace taxidyn::synth {

class IntervalResponse {
 public:
  // Modes with ω·h at most this are summed as a Taylor series by default (see above): up
  // to it the terms' magnitudes add to at most e^{ω·h} ≈ 7.4 times the sum. Up to π (a
  // mode at the sample grid's Nyquist frequency) they add to 23 times it, for ~35 terms.
  static constexpr double kSeriesMax = 2.0;
  static constexpr double kSeriesLimit = 3.2;  // the most series_max may be

  // Per mode: omega ≥ 0 [rad/time], 0 ≤ zeta < 1 [-], gen_mass > 0 [mass]; out_rows:
  // outputs × modes (e.g. the mode shapes at the gear attachments); h > 0: the sample
  // interval [time]. Critically and over-damped modes (ζ ≥ 1) are refused
  // (std::invalid_argument), as are sizes that do not match and non-finite values.
  // A rigid mode is ω = 0 (its ζ plays no part, as in discretize()). participation
  // (modes × inputs, optional): the modal forces per unit input, for beginInputs().
  IntervalResponse(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta,
                   const Eigen::VectorXd& gen_mass, const Eigen::MatrixXd& out_rows, double h,
                   const Eigen::MatrixXd& participation = Eigen::MatrixXd(), double series_max = kSeriesMax);

  int modes() const { return m_; }
  int outputs() const { return r_; }
  int inputs() const { return static_cast<int>(part_.cols()); }
  double step() const { return h_; }
  int seriesModes() const { return static_cast<int>(ser_.size()); }  // ω·h ≤ series_max
  int seriesOrder() const { return nser_; }  // degree of the summed polynomial

  // Sets the interval: x is 2 × modes, [q; q̇] at t_n; f0, f1 the modal forces at t_n and
  // t_n + h (linear in between). Does not allocate (given plain matrices/vectors).
  void begin(const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::Ref<const Eigen::VectorXd>& f0,
             const Eigen::Ref<const Eigen::VectorXd>& f1);
  // The same with the inputs u0, u1 at t_n and t_n + h (inputs() each; the modal forces
  // are participation·u): the series modes' forces enter through per-input sums, so
  // that this costs nothing per series mode for them. x is 2 × modes, column-major.
  void beginInputs(const double* x, const double* u0, const double* u1);

  // y[r] = Σ_j C_rj q_j(t_n + τ), ydot[r] = Σ_j C_rj q̇_j(t_n + τ), r < outputs(); ydot
  // may be null. τ ∈ [0, h] (a little outside still gives the exact response of the
  // linearly extrapolated force, with the series' round-off bound degrading slowly).
  void eval(double tau, double* y, double* ydot) const;
  void eval(double tau, Eigen::Ref<Eigen::VectorXd> y, Eigen::Ref<Eigen::VectorXd> ydot) const {
    eval(tau, y.data(), ydot.data());
  }

  // Every mode's state [q; q̇] at t_n + τ into x (2 × modes): O(modes · seriesOrder()).
  void state(double tau, Eigen::Ref<Eigen::MatrixXd> x) const;
  // The state at t_n + h, to carry into the next interval's begin().
  void endState(Eigen::Ref<Eigen::MatrixXd> x) const { state(h_, x); }

 private:
  int m_, r_;
  double h_;
  int nser_ = 3;  // series degree N: coefficients c_0 … c_N (the most of any mode)
  Eigen::VectorXd omega_, sigma_, minv_;  // ω, ζω, 1/M per mode
  Eigen::MatrixXd part_;                  // modes × inputs (beginInputs())
  std::vector<int> ser_, trig_;           // the modes of each kind (ser_: by degree, highest first)
  // Series modes, by position i in ser_ (its degree N_i = sdeg_[i], highest first). The
  // scaled Taylor coefficient d_k = c_k·h^k of q (s = τ/h) is
  //   d_k = A_k·q0 + B_k·q̇0h + C_k·a0h² + D_k·a1h³
  // (a0h² = f0·h²/M, a1h³ = (f1 − f0)·h²/M); wq_, wv_, wf0_, wf1_ hold the output rows
  // times A, B, C, D at [(moff_[i] + k)·R + r], k ≤ N_i, and uf0_, uf1_ the sums over
  // the modes of the last two times their participation, at [(k·R + r)·inputs + g].
  std::vector<int> sdeg_, moff_;
  std::vector<double> wq_, wv_, wf0_, wf1_, uf0_, uf1_;
  std::vector<double> abcd_;  // A, B, C, D themselves (state()): [4·(moff_[i] + k) + 0 … 3]
  // This interval's per series mode: q0, q̇0·h, a0h², a1h³ (the last two kept only by
  // begin(); beginInputs() keeps u0 and u1 − u0 in u0_, du_).
  std::vector<double> sq_, sv_, sa0_, sa1_, u0_, du_;
  bool from_inputs_ = false;
  // Σ over modes of C_rj × coefficient: pq_[k·R + r] (k ≤ N) of y, pv_[k·R + r] (k < N)
  // of ẏ. The trigonometric modes' α + β·τ is added to their first two.
  std::vector<double> pq_, pv_;
  // Trigonometric modes, by position i in trig_: σ, ω_d, 1/ω², 1/ω_d; this interval's P,
  // Q, α, β and the rate's Pd = −σP + ω_dQ, Qd = −σQ − ω_dP; ctr_ their output rows (by
  // output: ctr_[r·mt + i]) and cp_, cq_, cpd_, cqd_ the products with P, Q, Pd, Qd
  // (same layout).
  std::vector<double> tsig_, twd_, tiw2_, tiwd_, tp_, tq_, ta_, tb_, tpd_, tqd_;
  std::vector<double> ctr_, cp_, cq_, cpd_, cqd_;
  // The trigonometric modes' e^{−στ}·cos ω_dτ, e^{−στ}·sin ω_dτ at one τ (ec_, es_),
  // from their arguments (ea_ = −στ, eb_ = ω_dτ) in one vectorized call: scratch of the
  // const evaluations (an IntervalResponse is used by one thread at a time).
  mutable std::vector<double> ea_, eb_, ec_, es_;
  std::vector<double> tf0_, tf1_;  // the trigonometric modes' forces at t_n, t_n + h (beginInputs())
  void phasors(double tau) const;
  void beginSeries(const double* x);  // the series modes' state part of pq_
  void beginTrig(const double* x, const double* f0, const double* f1);  // by trig_ position
  void finishBegin();                 // pv_ from pq_
};

}  // namespace taxidyn::synth
