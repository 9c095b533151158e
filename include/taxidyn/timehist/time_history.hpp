#pragma once
// Direct time history of p modes plus the unsprung masses (docs/model.md): adaptive
// Dormand–Prince 5(4) with dense output on the sample grid, or classical RK4 at the
// sample step; either way no step straddles a runway breakpoint or a kink of the motion
// or lift, so each scheme keeps its order (docs/model.md, the kink rule).
#include <Eigen/Dense>
#include <limits>
#include <vector>

#include "taxidyn/common/modal_equation.hpp"
#include "taxidyn/gear/gear.hpp"
#include "taxidyn/runway/profile.hpp"
#include "taxidyn/statics/statics.hpp"
#include "taxidyn/stream/chunk.hpp"
#include "taxidyn/structure/modal_model.hpp"
#include "taxidyn/timehist/attachment.hpp"
#include "taxidyn/timehist/events.hpp"
#include "taxidyn/timehist/lift.hpp"
#include "taxidyn/timehist/motion.hpp"
#include "taxidyn/timehist/rk4.hpp"

namespace taxidyn::timehist {

// Copyable checkpoint: restoring it and going on gives bit-identical output.
struct TimeHistoryState {
  long step = 0;      // next sample to write, t = step·dt [-]
  Eigen::VectorXd x;  // [Δq (p), q̇ (p), z_u (g), ż_u (g)], increments about the static state:
                      // at sample `step` (RK4), at the end of the current step (adaptive)
  // Adaptive scheme only: the current step [t0, t0 + h] and its dense output.
  double t0 = 0.0;        // start of the current step [time]
  double h = 0.0;         // its length, 0 before the first step [time]
  double h_next = 0.0;    // proposed length of the next step [time]
  bool fsal = false;      // k.col(6) is f at the step's end on the next step's pieces
  Eigen::VectorXd x0;     // state at t0
  Eigen::MatrixXd k;      // n × 7 stage derivatives of the current step
  // The work done so far (TimeHistory's counters after the last window), so that a
  // resumed run's summary counts the whole run's.
  long rhs_evaluations = 0, split_steps = 0, accepted_steps = 0, rejected_steps = 0;
};

// The time integrator: classical RK4 at the output step, or Dormand–Prince 5(4) with
// error control, its dense output on the output grid, and steps that end on every
// runway breakpoint.
enum class Scheme { Rk4, Dopri5 };

// Per-gear quantities of one evaluation.
struct GearEval {
  double strut_force;  // F_s, total [force]
  double tire_force;   // F_t, total [force]
  double stroke;       // s, total [length]
  double stroke_rate;  // ṡ [length/time]
};

// How steps treat runway breakpoints: Split lands on them (keeps the order of the
// scheme); Ignore steps over them (first order; kept to show the difference).
enum class Breakpoints { Split, Ignore };

// The default tolerances of the config ([analysis] tolerance absent): the direct
// method's, and the hybrid's, whose strut forces feed a synthesis that is no more exact.
inline constexpr double kDirectTolerance = 1e-8, kHybridTolerance = 1e-7;

// Defaults: the config's ([analysis] integrator = "dopri5", the direct method's
// tolerance; run::integratorParams sets the run's).
struct IntegratorParams {
  Scheme scheme = Scheme::Dopri5;
  double tolerance = kDirectTolerance;    // Dopri5: relative error per step [-]
  double max_step = 0.05;                 // Dopri5: longest step [time]
  Breakpoints breaks = Breakpoints::Split;  // Rk4 only (Dopri5 always lands on them)
};

// Which rows of a window process() fills (by sample index `step`): rows with
// step % full == 0 get every column; the other rows with step % strut == 0 only the
// strut forces (block 0 of the gear chunk); the rest keep what they held. The adaptive
// scheme computes only what is asked for; the fixed-step one evaluates every sample
// anyway and fills every row. `full` must be a multiple of `strut`.
struct RowSelection {
  int full = 1;
  int strut = 1;
  // The strut forces of every strut-th row and nothing else (but at the run's first
  // sample, and every ~2^31 samples on): a pass whose other columns are not kept.
  static RowSelection strutForcesOnly(int strut) {
    return {strut * (std::numeric_limits<int>::max() / strut), strut};
  }
};

// One accepted step of the adaptive scheme: [t0, t0 + h] and the length it proposed for
// the next step [time].
struct RecordedStep {
  double t0, h, h_next;
};

// The steps of a pass (TimeHistory::recordSteps), for another pass to take again
// (TimeHistory::replaySteps): in time order, each starting where the one before ends.
struct StepRecord {
  std::vector<RecordedStep> steps;
};

// Columns of the modal chunk: q (total), q̇, q̈, each p wide.
// Columns of the gear chunk: for each quantity block (F_s, F_t, s, ṡ) one column per gear.
class TimeHistory {
 public:
  // `tracks[g]`: the runway under gear g (alive as long as this object). `lift`: the
  // lift, if `modes` has its row (ModalModel::lift_row); the statics include L(V(0)).
  TimeHistory(const structure::ModalModel& modes, const std::vector<gear::GearParams>& gears,
              const statics::StaticEquilibrium& statics, const std::vector<runway::Profile>& tracks,
              const MotionParams& motion, double dt, IntegratorParams ip = {},
              const LiftParams& lift = {});

  int modes() const { return p_; }
  int gears() const { return static_cast<int>(gears_.size()); }
  // Per gear, the strut and tire forces of the static state (stroke s_0, tire deflection
  // δ_0, rates 0) [force]: the reference every increment is taken from.
  const std::vector<double>& staticStrutForces() const { return fs0_; }
  const std::vector<double>& staticTireForces() const { return ft0_; }
  double dt() const { return dt_; }
  TimeHistoryState initialState() const;

  // Writes samples st.step .. st.step+rows−1 into the chunks (rows ≤ capacity) and
  // advances the state by `rows` steps. Throws NumericalError on an invalid state.
  void process(TimeHistoryState& st, int rows, stream::Chunk& modal, stream::Chunk& gear,
               RowSelection sel = {});

  // Motion the attachments get beyond this object's modes (null: none), from the next
  // process() on; alive as long as it is set. With one, the adaptive scheme's steps end
  // at the end of every process() call and each call recomputes its first stage (the
  // input may have changed since the state was made).
  void setAttachmentInput(AttachmentInput* input) {
    input_ = input;
    inputChanged();
  }

  // Adaptive scheme: from the next process() on, each call clears *rec and records in it
  // the step in progress at its start (the one its first samples may lie in; none in the
  // initial state), then every step it takes (null: no record). The vector keeps its
  // storage, so once it has grown recording does not allocate.
  void recordSteps(StepRecord* rec) {
    record_ = rec;
    if (rec && rec->steps.capacity() < 256) rec->steps.reserve(256);  // a window's steps, as a rule
  }
  // Adaptive scheme: from the next process() on, the steps are taken from *rec instead of
  // chosen by the error control (null: chosen), with the same stages, dense output, events
  // and breakpoints but no error estimate and no rejection. A step that starts where a
  // recorded one starts has its length, to the bit; one that starts inside a recorded
  // step ends where that one ends; a runway breakpoint and, with an attachment input, the
  // window's end cut a step that goes past them. So a pass that replays its own record
  // from the same state with the same input repeats it bit for bit, and one with another
  // input differs by the input only. A step that faults (NumericalError in a stage, a
  // non-finite end) or finds no recorded step for its start goes on adaptively, from its
  // start, for the rest of that process() call (logged at debug level; counted by
  // replayFallbacks()). *rec must not be the record being written.
  void replaySteps(const StepRecord* rec) { replay_ = rec; }
  // From the next process() on, the attachment input is told each sample's strut forces
  // before any step past that sample (AttachmentInput::sampled()): the adaptive scheme
  // evaluates them at the end of each step instead of in batches of kBatchSamples.
  void setCausal(bool causal) { causal_ = causal; }
  // Adaptive scheme: the error control's tolerance from the next step on (> 0) [-].
  void setTolerance(double tolerance) { ip_.tolerance = tolerance; }
  double tolerance() const { return ip_.tolerance; }
  // process() calls whose replay fell back to the error control [-].
  long replayFallbacks() const { return fallbacks_; }

  // Runway position of gear g at time t [length].
  double gearPosition(int g, double t) const { return x0_[g] + motion_.distance(t); }
  // When gear g's wheel reaches runway position x (+inf: never).
  double timeAtPosition(int g, double x) const { return motion_.timeAt(x - x0_[g]); }
  // Counters: right-hand-side evaluations and steps split at breakpoints.
  long rhsEvaluations() const { return rhs_count_; }
  long splitSteps() const { return split_count_; }
  // Adaptive scheme: accepted and rejected steps.
  long acceptedSteps() const { return accepted_; }
  long rejectedSteps() const { return rejected_; }
  // The counters continue from a state's (a resumed run).
  void restoreCounters(const TimeHistoryState& st) {
    rhs_count_ = st.rhs_evaluations;
    split_count_ = st.split_steps;
    accepted_ = st.accepted_steps;
    rejected_ = st.rejected_steps;
  }

  // Events of the accepted steps since the last clearEvents(), in step order (a step
  // of the adaptive scheme may end after the last sample of the window). The buffer is
  // reserved once and kept by clearEvents(), so draining it each window does not allocate.
  const std::vector<Event>& events() const { return events_; }
  void clearEvents() { events_.clear(); }

 private:
  // The attachment input at t into w_, wd_ (zeros without one). Asked again at the same
  // t (a step's last two stages and its end's watch), the last answer: the input changes
  // only between process() calls and when it is told a sample (inputChanged()).
  void attachmentAt(double t) const {
    if (input_ && !(t == w_t_)) {
      input_->at(t, w_.data(), wd_.data());
      w_t_ = t;
    }
  }
  void inputChanged() const { w_t_ = std::numeric_limits<double>::quiet_NaN(); }
  // Stroke s and stroke rate sd of gear g in state x at time t (the attachment input at
  // t in w_, wd_); throws NumericalError
  // if the stroke exhausts the air volume.
  void kinematics(int g, double t, const Eigen::VectorXd& x, double& s, double& sd) const;
  // Strut forces of batch samples k0 … k0+nk−1 (element k·gears() + g: gear g at time
  // bat_t_[k], stroke bat_s_, rate bat_sd_) into bat_f_.
  void strutForces(int k0, int nk);
  // Causal: batch sample k's strut forces told to the input (sample `step`), then made
  // again with its answer and told again (see dopri5.cpp).
  void tellCausal(int k, long step);
  // Throws NumericalError if a strut force of batch sample k is not finite.
  void checkStrutForces(int k) const;
  // What the events watch on one gear at one instant.
  struct Watch {
    double stroke;   // s [length]
    double contact;  // min(k_t·δ, k_t·δ + c_t·δ̇): F_t > 0 exactly when this is > 0 [force]
    double delta;    // tire deflection δ [length]
    double tire;     // F_t [force]
  };
  // The right-hand side at batch sample k (time, strokes, rates and strut forces in the
  // batch; state x): what rhs() does after the strut forces, with the same arithmetic.
  // `watched`, if given, gets the events' quantities of the same evaluation.
  void rhsWithStrutForces(int k, const Eigen::VectorXd& x, const double* x_piece,
                          Eigen::VectorXd& xdot, GearEval* eval, Watch* watched = nullptr);
  // ẋ at (t, x); the profile piece of gear g is the one containing x_piece[g].
  void rhs(double t, const Eigen::VectorXd& x, const double* x_piece, Eigen::VectorXd& xdot,
           GearEval* eval, Watch* watched = nullptr);

  void processRk4(TimeHistoryState& st, int rows, stream::Chunk& modal, stream::Chunk& gear);
  void processDopri(TimeHistoryState& st, int rows, stream::Chunk& modal, stream::Chunk& gear,
                    RowSelection sel);
  // One accepted Dormand–Prince step from the end of the current one: chosen by the error
  // control, or the replayed record's.
  void dopriStep(TimeHistoryState& st);
  // The replayed step from t (a breakpoint at tb): its length h and whether it ends on the
  // breakpoint; false if the record has none that covers t.
  bool replayedStep(double t, double tb, double& h, bool& on_break);
  // The first breakpoint time after t (+inf if none): a wheel on a profile breakpoint,
  // or a kink of the motion or of the lift (kink_times_) [time].
  double nextBreakTime(double t) const;
  // Writes row i of the chunks from the state x at t (derivative in work_.k1).
  void record(int i, const Eigen::VectorXd& x, stream::Chunk& modal, stream::Chunk& gear) const;

  // The watched quantities of every gear in state x at t, on the runway piece that starts
  // there at a breakpoint (as the right-hand side at a sample has it): a function of
  // (t, x) only, so that consecutive steps agree on their shared end.
  void watch(double t, const Eigen::VectorXd& x, Watch* out) const;
  // Appends the events of the step [ta, tb] from watch_a_ (at ta) and watch_b_ (at tb),
  // each located by linear interpolation of its quantity.
  void detectEvents(double ta, double tb);
  // Sorts the events from index `first` on by time (a step's, which follow the earlier ones).
  void sortEvents(size_t first);
  // Dopri5: the times of events[first…] of the step [t, t + h] found on its dense output
  // (cont_ set by denseCoefficients), to 1e-9·dt.
  void refineEvents(size_t first, double t, double h);
  // Dopri5 dense output: the coefficients of the step from x0 to x1 (stages k, length h)
  // into cont_, and the state at θ ∈ [0, 1] from them.
  void denseCoefficients(const Eigen::VectorXd& x0, const Eigen::VectorXd& x1, const Eigen::MatrixXd& k, double h);
  void denseState(double th, Eigen::VectorXd& x) const;

  int p_;
  std::vector<gear::GearParams> gears_;
  std::vector<const runway::Profile*> tracks_;  // per gear
  Motion motion_;
  Lift lift_;
  double lift0_ = 0.0;             // L at t = 0, in the statics [force]
  Eigen::VectorXd lift_row_;       // modal force per unit lift (p; empty: no lift)
  std::vector<double> kink_times_; // Motion::kinkTimes over the run, with the lift's kink speeds
  double dt_;
  IntegratorParams ip_;
  std::vector<double> x0_;       // gear runway positions at t = 0 [length]
  std::vector<double> s0_, delta0_, fs0_, ft0_, mu_;  // static stroke, tire deflection, forces; unsprung mass
  std::vector<double> r0_;       // static runway height under each wheel [length]
  Eigen::VectorXd q0_;           // static modal coordinates (p) [modal]
  Eigen::MatrixXd phig_;         // p × g: mode-shape w at the gear nodes
  Eigen::MatrixXd partic_;       // p × g: modal force per unit strut force (count·φ)
  ModalCoefficients eq_;         // the modal equation's coefficients per mode
  // Work space (allocated once).
  Rk4Work work_;
  Eigen::VectorXd xs_, xe_, err_;  // Dopri5 stage state, step end, error estimate
  stream::RowMatrix cont_;         // Dopri5 dense output coefficients of the current step, n × 5
  std::vector<double> dfs_, piece_, breaks_;
  std::vector<GearEval> eval_;
  // Events: the watched quantities at a step's start and end, the tabulated profiles'
  // ends on each gear's track, and the buffer the run drains after each window.
  struct TrackEnd {
    int gear;
    int feature;  // index into the track's Profile::tableEnds()
    double x;     // runway position of the table's last point [length]
  };
  std::vector<Watch> watch_a_, watch_b_, watch_c_;  // step start, end, and a refinement point
  bool watch_carried_ = false;  // Dopri5: watch_a_ holds the last step's end (within one process() call)
  std::vector<TrackEnd> track_ends_;
  std::vector<Event> events_;
  // The strut-force batch: the samples of a step that need only the forces are gathered
  // and evaluated together (gear::strutForceTotals); slot kBatchSamples is the
  // right-hand side's, whose gears are evaluated together too.
  static constexpr int kBatchSamples = 32;
  std::vector<double> bat_t_, bat_s_, bat_sd_, bat_f_;
  // Causal (setCausal()): each batched sample's attachment motion, and tellCausal()'s
  // scratch (per gear).
  std::vector<double> bat_w_, bat_wd_, again_w_, again_wd_, again_s_, again_sd_, again_f_;
  std::vector<int> bat_row_;                      // chunk row of each batched sample
  std::vector<char> bat_full_;                    // whether it is a full sample (rhs, record)
  Eigen::MatrixXd bat_x_;                         // a full sample's dense-output state (n × batch)
  std::vector<double> bat_piece_;                 // and its runway pieces (gears per sample)
  AttachmentInput* input_ = nullptr;
  mutable std::vector<double> w_, wd_;  // its displacement and velocity per gear
  mutable double w_t_ = std::numeric_limits<double>::quiet_NaN();  // at this time (NaN: none)
  double window_end_ = 0.0;             // with an input: the adaptive steps end here [time]
  // Recording and replaying steps (recordSteps, replaySteps); within one process() call:
  // the next recorded step to look at and whether the replay has fallen back.
  StepRecord* record_ = nullptr;
  const StepRecord* replay_ = nullptr;
  size_t replay_next_ = 0;
  bool replay_off_ = false;
  bool causal_ = false;  // setCausal()
  long fallbacks_ = 0;
  long rhs_count_ = 0;
  long split_count_ = 0;
  long accepted_ = 0, rejected_ = 0;
};

}  // namespace taxidyn::timehist
