#pragma once
// The iterative hybrid's higher modes at the gear attachments (issue 15): the modes the
// time history does not integrate, driven by the strut forces (and the lift) of the
// previous iterate, held linearly between samples as the synthesis holds them, and their
// displacement and velocity at the attachments in closed form at any time of a window
// (IntervalResponse inside a sample interval; the exact recurrence from one sample to
// the next). What the time history sees through timehist::AttachmentInput.
#include <Eigen/Dense>
#include <limits>
#include <vector>

#include "taxidyn/stream/chunk.hpp"
#include "taxidyn/synth/interval_response.hpp"
#include "taxidyn/synth/mode_recurrence.hpp"
#include "taxidyn/timehist/attachment.hpp"

namespace taxidyn::synth {

// Copyable checkpoint at a window boundary.
struct HigherModesState {
  long step = 0;      // the next window's first sample n0 [-]
  Eigen::MatrixXd x;  // 2 × modes: [q; q̇] increments at sample n0 − 1
  Eigen::VectorXd u;  // the inputs at sample n0 − 1 (increments) [force]
};

// Between samples: the exact response, or the cubic Hermite interpolant of the exact
// states at the interval's two samples (what an estimate needs: its error is O(dt⁴) of a
// smooth response; the window's inputs are known when it is set, so the attachments'
// motion at every sample of it is computed then, one recurrence step a sample, and an
// evaluation costs a cubic per gear).
//
// The exact response, where every dynamic mode has ω·dt ≤ π (the default quasi-static
// cutoff is the Nyquist frequency): the two-point Hermite polynomial of degree 2P + 1
// through the attachments' first P derivatives at both ends of the interval. Inside an
// interval the held input is linear, so each mode's response there is its free
// oscillation (the roots of modulus ω) plus a line: its derivatives at a sample follow
// from the state there by the modal equation's own recurrence, and the interpolant's
// error is at most (ω·dt/2)^(2P+2)/(2P+2)! of the mode's free amplitude; P is the least
// for which that is ≤ kPolynomialError for the fastest dynamic mode (P = 8 at ω·dt = π).
// The derivatives are weighted sums of the sample states, so they are the window's
// convolutions as w and ẇ are, and an evaluation costs two polynomials per gear.
// Otherwise (a dynamic mode above ω·dt = π): IntervalResponse, a series per slow mode
// and an exp and a sincos per fast one at every evaluation.
enum class BetweenSamples { Exact, Hermite };

class HigherModes : public timehist::AttachmentInput {
 public:
  // Per mode omega, zeta (< 1), gen_mass; participation: modes × inputs (modal force per
  // unit input); rows: gears × modes (w at the attachments); dt: the sample step;
  // window: the most samples a window holds. Throws std::invalid_argument on sizes
  // that do not match (IntervalResponse's rules for the modes).
  //
  // Modes with omega above quasi_static_above [rad/time] enter by their static
  // flexibility (the residual flexibility of the mode-acceleration method): their
  // displacement at the attachments is Σ_j rows_gj·f_j(t)/(ω_j²·M_j) of the held modal
  // forces, its rate that of the held forces' slope. What that leaves out is their
  // dynamic amplification, O((ω_f/ω_j)²) of their static share at a forcing frequency
  // ω_f, and the transient each kink of the hold starts, O(|Δḟ|/(ω_j·f)) of it: the
  // exact response of a mode far above what drives it, at the cost of a few products
  // per evaluation instead of an exp and a sincos per mode. Every other mode is exact.
  HigherModes(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta, const Eigen::VectorXd& gen_mass,
              const Eigen::MatrixXd& participation, const Eigen::MatrixXd& rows, double dt, int window,
              BetweenSamples between = BetweenSamples::Exact,
              double quasi_static_above = std::numeric_limits<double>::infinity());

  // From the next setWindow() on (one built Exact may switch to Hermite and back; one
  // built Hermite only stays so: std::logic_error). The states on the samples are the
  // same bits either way; one built Exact for windows of at most kConvolveUpTo samples
  // takes its Hermite samples (w, ẇ at the attachments) from the inputs' convolution
  // instead of the recurrence's steps (the same to round-off; several passes over a
  // window cost the recurrence once).
  void setBetween(BetweenSamples between);
  BetweenSamples between() const { return between_; }

  // The relative error bound of the exact response's polynomial (see BetweenSamples).
  static constexpr double kPolynomialError = 1e-12;
  // The derivatives its polynomial takes at each end of an interval (built Exact); 0:
  // the exact response is IntervalResponse's (a dynamic mode above ω·dt = π).
  int polynomialOrder() const { return exact_order_; }

  int modes() const { return m_ + n_qs_; }  // every mode, dynamic or quasi-static
  int dynamicModes() const { return m_; }   // those with their exact response
  int quasiStaticModes() const { return n_qs_; }
  int inputs() const { return static_cast<int>(part_.cols()); }
  HigherModesState initialState() const;  // at rest before sample 0

  // The window from st: u.data.row(i) the inputs at sample st.step + i, i < u.rows
  // (≤ window, ≥ 1); the inputs past the window's last sample are extrapolated linearly.
  // Does not allocate.
  void setWindow(const HigherModesState& st, const stream::Chunk& u);
  // st advanced over the window (to the sample after its last), with its inputs.
  void commit(HigherModesState& st);

  // Causal inputs (built Exact for windows of at most kConvolveUpTo samples: canFollow()):
  // from the next sampled() on, until follow(nullptr, 0), inputs g < n at each sample the
  // time history tells are its strut forces less offsets[g], and those after it on the
  // parabola through it and the two samples before (the line through it and the window's
  // start after the first; before it, the parabola through the start and the two samples
  // set after it); the window's response follows them (its samples recomputed from the
  // first changed one as they are next asked for). The last sample told may be told
  // again: the new forces replace it.
  bool canFollow() const { return impulse_.rows() > 0; }
  void follow(const double* offsets, int n);

  void from(double t) override;
  void at(double t, double* w, double* wd) override;
  void sampled(long step, const double* strut_force) override;

 private:
  long interval(double t, double& tau) const;  // the sample interval containing t, τ in it
  // The state (2 × modes, column-major) at sample k ≥ n0 − 1 of the window: stepped once
  // a window and kept (xs_), or, past the kept samples, in cur_x_.
  const double* stateAt(long k);
  long inputRow(long k) const;  // u_'s row of sample k (past the extrapolated one: it)
  void modalForce(long k, Eigen::VectorXd& f) const;  // at sample k, from the window's inputs
  // One recurrence step from the state x at sample k into out, with f0_ the forces at k:
  // f0_ is then those at k + 1.
  void step(long k, const double* x, double* out);
  // w, ẇ at the attachments of the state x (2 × modes, column-major).
  void project(const double* x, double* w, double* wd) const;
  // Every projection samples_ keeps of the state x into row (nproj_ · gears): w, ẇ, then
  // the scaled derivatives' state parts (see wts_).
  void projectAll(const double* x, double* row);
  // samples_ for the window (Hermite or the exact polynomial): once, at the first
  // evaluation after setWindow().
  void prepare();
  // The polynomial of interval k (the exact response's): its slot of poly_ from samples_
  // and u_, kept until they change (dropPolynomials).
  void beginPolynomial(long k);
  // Interval r's slot (r = k − (n0 − 1)), and the slots from r = from on marked stale.
  double* polynomial(long r) { return poly_.data() + static_cast<size_t>(r) * ng_ * 2 * (exact_order_ + 1); }
  void dropPolynomials(long from);
  void sweep();  // Hermite: samples_ and last_x_ from the window's start
  // Hermite, short windows (built Exact: see impulse_): samples_ as the window's free
  // response (kept while its start state is the same) plus the inputs' convolution with
  // the attachments' response to a unit input.
  void convolve();
  // samples_' columns the pass needs: every projection for the polynomial, w and ẇ for
  // the cubic (each row's first 2·ng).
  int usedColumns() const { return order_ >= 2 ? nproj_ * ng_ : 2 * ng_; }
  // Causal inputs: samples_' rows valid_rows_ … upto from known_ and the extrapolation.
  void ensureRows(int upto);
  // known_'s rows r ≥ from plus the inputs i of [i0, i1) at sample row s ≥ 1 (u_'s row
  // min(s, rows + 1)), through impulse_: rows r ≥ s, the columns in use.
  void addResponse(stream::RowMatrix& out, int s, int i0, int i1, int used, const double* u = nullptr);

  // The modes split by quasi_static_above: the dynamic ones' data, and the others'
  // static flexibility at the attachments (gears × inputs).
  struct Split {
    Eigen::VectorXd omega, zeta, mass;
    Eigen::MatrixXd part, rows, flex;
    int quasi_static = 0;
  };
  static Split split(const Eigen::VectorXd& omega, const Eigen::VectorXd& zeta, const Eigen::VectorXd& gen_mass,
                     const Eigen::MatrixXd& participation, const Eigen::MatrixXd& rows, double above);
  HigherModes(Split s, double dt, int window, BetweenSamples between);
  // The quasi-static modes' w, ẇ at the attachments added at τ in sample interval k.
  void addQuasiStatic(long k, double tau, double* w, double* wd) const;
  // The dynamic modes' w, ẇ at τ in sample interval k (≥ n0 − 1).
  void dynamicAt(long k, double tau, double* w, double* wd);

  int m_, ng_, n_qs_;
  double dt_;
  Eigen::MatrixXd flex_;  // gears × inputs: the quasi-static modes' static flexibility
  Eigen::MatrixXd part_, rows_;  // modes × inputs, gears × modes
  std::vector<double> rows2_;     // per gear, its row with every entry twice (project())
  std::vector<ModeRecurrence> rec_;
  // rec_'s coefficients by kind, mode by mode (a vectorizable step): a00 a01 a10 a11,
  // b0(0) b1(0) b0(1) b1(1).
  std::vector<double> coef_[8];
  IntervalResponse ir_;
  stream::RowMatrix u_;       // (window + 2) × inputs: row r is sample n0 − 1 + r
  long n0_ = 0;
  int rows_in_ = 0;           // samples of the window
  // Exact: the window's states at samples n0 − 1 + r, r < cached_ (row r: 2 × modes).
  std::vector<double> xs_;
  int cache_rows_ = 0, cached_ = 0;
  bool exact_capable_ = false;  // built Exact (xs_ sized)
  Eigen::MatrixXd cur_x_;  // 2 × modes at sample cur_k_ (Hermite's sweep; past the kept samples)
  long cur_k_ = 0, begun_ = 0;
  bool has_begun_ = false;
  Eigen::VectorXd f0_, f1_;  // modal forces, scratch
  BetweenSamples between_;
  Eigen::MatrixXd step_x_;  // 2 × modes, scratch of stateAt() and sweep()
  // Hermite: w, ẇ at the attachments at samples n0 − 1 … n0 + rows + 1 (row r: sample
  // n0 − 1 + r; w of gear g in column g, ẇ in ng + g), and the state at the window's last
  // sample (what commit() carries on).
  stream::RowMatrix samples_;
  Eigen::MatrixXd last_x_;
  // Built Exact with a window of at most kConvolveUpTo samples: row i·(window + 3) + j
  // of impulse_ holds w, ẇ at the attachments (columns as samples_'s) j samples after a
  // unit input i at one sample, alone (its hold from the sample before and to the one
  // after; zero state before). free_: the
  // window's response to its start state and its start input alone, as samples_, for the
  // start state in free_x_, free_u_ at free_n0_ (−1: none yet).
  static constexpr int kConvolveUpTo = 64;
  stream::RowMatrix impulse_, free_;
  // The free response's states (rows × 2·modes) and their projections (by column), scratch.
  std::vector<double> free_states_, free_w_, free_wd_;
  Eigen::MatrixXd free_x_;
  Eigen::VectorXd free_u_;
  long free_n0_ = -1;
  Eigen::VectorXd w_, wd_;  // per gear, scratch
  std::vector<double> proj_a_, proj_b_;  // projectAll()'s scratch: (nproj − 2)·gears each
  // The exact response's polynomial (see BetweenSamples): P derivatives a side, or 0 (the
  // series); order_: the P in use (1: the cubic, BetweenSamples::Hermite).
  int exact_order_ = 0, order_ = 1;
  // Projections a gear in samples_, impulse_ and free_ (column n·ng + g): n = 0 w, n = 1
  // ẇ, n ≥ 2 the state part of the scaled derivative ŵ_n = dt^n/n!·w^(n) (the sample's
  // own, from the right: the interval's slope enters below). 2 unless built Exact with a
  // polynomial.
  int nproj_ = 2;
  // Per n ≥ 2 and gear (at ((n − 2)·ng + g)·2m): the weights of q_j and q̇_j (interleaved,
  // as the state) in ŵ_n's state part; gin_, din_ (row (n − 2)·ng + g, a column an
  // input): the weights of the input at the sample and of its change over the interval.
  std::vector<double> wts_;
  Eigen::MatrixXd gin_, din_;
  // The polynomial of each interval of the window, r = k − (n0 − 1) (a step's stages and
  // the samples it covers come back to the same ones): per gear, a_0 … a_P then b_0 … b_P
  // (p = (1 − x)^(P+1)·A(x) + x^(P+1)·B(1 − x), x = τ/dt); poly_ok_[r]: slot r is up to
  // date; binom_[k] = C(P + k, k).
  std::vector<double> poly_, binom_, ya_, yb_;
  std::vector<char> poly_ok_;
  bool ready_ = false;
  // Causal inputs (follow()): the offsets, the inputs they apply to (0: none), and the
  // leading rows of samples_ that are up to date with u_.
  std::vector<double> follow_off_;
  int follow_n_ = 0, valid_rows_ = 0;
  // Causal inputs: step_, ramp_ and quad_ (impulse_'s layout) the response j samples
  // after a unit input held from a sample on, after one growing by one a sample from it,
  // and after one of the triangular numbers 1, 3, 6, … (Σ_{l≤j} impulse(l), Σ_{l≤j}
  // step(l), Σ_{l≤j} ramp(l)); known_ (samples_' layout): the free response
  // plus the inputs' response up to the last sample told (known_k_, a row), those not
  // followed throughout.
  stream::RowMatrix step_, ramp_, quad_, known_;
  int known_k_ = 0;
  std::vector<double> curv_;  // per followed input: its parabola's second difference
  std::vector<double> told_;  // scratch of sampled(): the told input, or a retold one's change
};

}  // namespace taxidyn::synth
