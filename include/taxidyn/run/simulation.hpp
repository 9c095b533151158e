#pragma once
// The model built from a config and the loop that drives the stream:
// time history → loads → summary and sinks, one window at a time.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "taxidyn/common/anderson.hpp"
#include "taxidyn/config/config.hpp"
#include "taxidyn/loads/load_recovery.hpp"
#include "taxidyn/runway/profile.hpp"
#include "taxidyn/stream/sink.hpp"
#include "taxidyn/stream/summary.hpp"
#include "taxidyn/structure/grid_model.hpp"
#include "taxidyn/structure/modal_model.hpp"
#include "taxidyn/synth/higher_modes.hpp"
#include "taxidyn/synth/synth.hpp"
#include "taxidyn/statics/statics.hpp"
#include "taxidyn/timehist/time_history.hpp"

namespace taxidyn::run {

// The constant model of a run (ModalModel, gears, runway, motion).
struct Model {
  config::RunConfig cfg;
  structure::ModalModel modes;          // all modes, with the run's gear rows and channel maps
  statics::StaticEquilibrium statics;   // static state in the time history's modes
  std::vector<runway::Profile> tracks;  // the runway under each gear (its lateral track)
  // An imported model's grids and lumped masses (for a save); null for a stick model.
  std::shared_ptr<const structure::GridModel> grids;
  // A stick model's: the eigensolver that solved its modes (structure::eigenSolverName);
  // empty for an imported or loaded model.
  std::string eigensolver;
};
// Mode shapes of stick models by their params' fingerprint: one eigensolution per
// structure in a process, shared by every run of it (a sweep's cases that do not change
// the structure). Not thread-safe; a forked process inherits what is in it.
// An imported structure's model (read from its files once per key: the files' names,
// sizes and modification times, the import's settings and the run's request) is kept
// too, with its grids.
class ModeCache {
 public:
  // The shapes of `p` (`count` modes wanted, 0: all; structure::solveModes), solved on
  // the first call for its fingerprint and count.
  std::shared_ptr<const structure::ModeShapes> get(const structure::StickParams& p, int count = 0);
  int solved() const { return solved_; }   // eigensolutions computed, imports read [-]
  int hits() const { return hits_; }       // calls answered from the cache [-]

  struct Imported {
    structure::ModalModel modes;
    std::shared_ptr<const structure::GridModel> grids;
    std::string note;
  };
  // The imported model under `key`, made by `read` on the first call.
  const Imported& imported(const std::string& key, const std::function<Imported()>& read);

 private:
  std::map<std::string, std::shared_ptr<const structure::ModeShapes>> shapes_;
  std::map<std::string, Imported> imported_;
  int solved_ = 0, hits_ = 0;
};

// Throws ConfigError (file = cfg.file) when the model cannot be built. With a cache, a
// stick model's modes and an imported model come from it. A stick model has the modes
// the run uses (its time history's and its synthesis's: a large model solves only
// those), or every mode with all_modes (listing and comparing them).
Model buildModel(const config::RunConfig& cfg, ModeCache* cache = nullptr, bool all_modes = false);
// The modes of a stick model the run of `cfg` uses, rigid ones included [-].
int modesUsed(const config::RunConfig& cfg);
// What a cache keys the config's structure by: two configs with the same key share it.
std::string modelKey(const config::RunConfig& cfg);

// Writes the model of `model` in the neutral modal format (import/modal_file.hpp):
// its modes, grids, shapes and every channel's recovery map.
void saveModalModel(const Model& model, const std::string& path);

// Wall seconds of the run's stages, summed over its windows (one thread: its CPU time,
// plus what other processes took meanwhile). output: the sinks' write(), formatting
// included; of it, writing: handing the bytes to the system (the sinks' writeSeconds()
// during the stream; their closing comes after it).
struct StageSeconds {
  double time_history = 0, coupling = 0, synthesis = 0, recovery = 0, summary = 0, output = 0, writing = 0;
};

struct RunStats {
  long steps = 0;           // integration steps taken [-]
  long output_rows = 0;     // rows written to the sinks [-]
  long rhs_evaluations = 0; // right-hand-side evaluations of the time history [-]
  long split_steps = 0;     // steps split at runway breakpoints [-]
  long accepted_steps = 0;  // adaptive scheme: accepted steps [-]
  long rejected_steps = 0;  // adaptive scheme: rejected trial steps [-]
  double wall_seconds = 0;  // [s]
  long peak_rss_bytes = 0;  // [bytes]
  StageSeconds stages;      // this process's part of the run (not a resumed run's past)
  // Hybrid with the decoupling estimate: per gear the largest change of the strut force
  // in the first correction [force]; the time it failed at (−1: it did not) [time].
  std::vector<double> decoupling;
  double decoupling_failed_at = -1;
  // Iterative hybrid: windows, time-history passes in all, the most in one window, and
  // the windows that went on unconverged (nonconvergence = "warn") [-].
  long windows = 0, iterations = 0, most_iterations = 0, unconverged = 0;
};

// The coupling of the time history with the higher modes: the iterative hybrid's, or the
// plain hybrid's decoupling estimate (its first correction, run beside it).
struct CouplingState {
  synth::HigherModesState hi;         // the higher modes the (shadow) time history sees
  timehist::TimeHistoryState shadow;  // hybrid: the first correction's time history
  std::vector<double> decoupling;     // hybrid: per gear the largest first correction [force]
  double failed_at = -1;              // hybrid: the shadow's time history failed here [time]
  long windows = 0, iterations = 0, most_iterations = 0, unconverged = 0;  // iterative
  long last_passes = 0;  // iterative: the passes of the last iteration window
  // Iterative: each gear's input (strut-force increment) at samples n0 − 2 and n0 − 3
  // (rows 0 and 1; hi.u is n0 − 1's), from which a causal first pass extrapolates.
  Eigen::MatrixXd u_before;
};

// Every stage's state at a window boundary: a copy is a checkpoint.
struct SimulationState {
  timehist::TimeHistoryState th;
  synth::SynthState synth;  // empty for the direct time history
  CouplingState coupling;   // empty unless iterative or with the decoupling estimate
};

// Progress callback: simulated time reached and the run's duration.
using Progress = std::function<void(double t, double duration)>;

class Simulation {
 public:
  explicit Simulation(const Model& model);

  const std::vector<std::string>& channelNames() const { return names_; }
  const std::vector<std::string>& channelUnits() const { return units_; }
  // Channel values in the static equilibrium.
  const std::vector<double>& staticValues() const { return static_; }
  // What the run's summary is built on: the channels, their static values and kinds
  // (acceleration in g: a channel of unit "g"), output.ride_threshold, every gear's
  // static tire force and its column in the gear chunk advance() gives the summary,
  // and the runway positions (motion.start + X(t) for the aircraft, its foremost gear;
  // each gear's own start + X(t)). Self-contained: it does not refer to this object.
  stream::SummaryLayout summaryLayout() const;
  long totalSteps() const { return n_samples_ - 1; }
  double dt() const { return m_.cfg.analysis.dt; }
  double duration() const { return m_.cfg.motion.duration; }
  // Throws ConfigError if `st` does not fit this simulation (a checkpoint of another model).
  void checkState(const SimulationState& st, const std::string& file) const;
  // The synthesis backend in use (hybrid only).
  synth::Backend synthBackend() const { return backend_; }
  // Samples per window: the config's, or the backend's default.
  int window() const { return a_.window; }
  // Relative tolerance of the adaptive time history: the config's, or the method's default.
  double tolerance() const { return a_.tolerance; }

  SimulationState initialState() const;
  // Counters so far (steps and rows of this process's windows), with the given wall time.
  RunStats stats(double wall_seconds) const;
  // A resumed run: the rows its outputs already held.
  void resumeCounters(long output_rows, const SimulationState& st) {
    output_rows_ = output_rows;
    th_.restoreCounters(st.th);
    coupling_ = st.coupling;
  }
  bool finished(const SimulationState& st) const { return st.th.step >= n_samples_; }
  // Logs the statics' warnings (a static stroke above 90 % of the stroke) as events at
  // t = 0 and counts them in `summary` if there is one: once per run, not on a resume.
  void reportStaticEvents(stream::Summary* summary) const;
  // One window through every stage: the summary gets every sample, sinks the output rows.
  // The time history's events are logged (and counted in the summary) first; one that
  // analysis.stop_on lists throws NumericalError at its time, before the window is written.
  void advance(SimulationState& st, const std::vector<stream::Sink*>& sinks,
               stream::Summary* summary);
  // Runs to the end from the start: begin, every window, finish.
  RunStats run(const std::vector<stream::Sink*>& sinks, stream::Summary* summary,
               const Progress& progress = {});

 private:
  // Output channels of the samples in `modal` (load modes) and `gear`, on the rows
  // whose step is a multiple of `every` (the others are neither written nor summarized).
  void fillChannels(const loads::LoadRecovery& loads, const stream::Chunk& modal,
                    const stream::Chunk& gear, stream::Chunk& out, int every = 1) const;
  // Throws NumericalError naming time and channel if a value is beyond the sanity bound.
  void checkBounds(const stream::Chunk& out, int every) const;
  // Logs and counts the time history's events up to time `until`, then empties its
  // buffer; throws NumericalError at the first one analysis.stop_on lists.
  void reportEvents(stream::Summary* summary, double until);
  // The synthesis's inputs from the gear chunk: the strut-force increments per gear,
  // then the lift's (if any) at each row's time.
  void strutInputs(const stream::Chunk& gear, stream::Chunk& u) const;
  // Iterative hybrid: the window's time history, repeated with the higher modes' motion
  // from the last pass's strut forces until they agree to analysis.iteration_tolerance.
  void iterate(SimulationState& st, int rows, timehist::RowSelection sel);
  // One iteration window of `rows` samples into modal, gear (from row 0).
  void iterateSpan(SimulationState& st, int rows, timehist::RowSelection sel, stream::Chunk& modal,
                   stream::Chunk& gear);
  // Hybrid: the first correction of the window beside it, for the decoupling estimate.
  void firstCorrection(SimulationState& st, int rows, timehist::RowSelection sel);
  // Hybrid: synthesize the load modes from the time history's strut forces (the load
  // modes on the rows every `every`).
  void synthesize(SimulationState& st, const stream::Chunk& modal, const stream::Chunk& gear,
                  int every);

  const Model& m_;
  config::AnalysisParams a_;  // the config's, window and tolerance resolved
  bool hybrid_;
  structure::ModalModel th_modes_;    // modes of the time history
  structure::ModalModel load_modes_;  // modes the loads are recovered from
  Eigen::VectorXd q_load0_;           // static coordinates of the load modes
  std::vector<int> flex_;             // load-mode index of each synthesized (flexible) mode
  std::vector<int> flex_pos_;         // synthesis column of each load mode, −1 for rigid ones
  timehist::TimeHistory th_;
  loads::LoadRecovery loads_;        // all load modes: names, statics
  loads::LoadRecovery kept_loads_;   // the modes carried as modal outputs (all but the synthesis's fast ones)
  std::vector<int> keep_;            // load-mode indices of kept_loads_'s inputs
  synth::Backend backend_ = synth::Backend::Recurrence;
  std::unique_ptr<synth::Synth> synth_;  // flexible load modes (hybrid only)
  std::vector<loads::GearQuantity> gear_q_;
  std::vector<std::string> names_, units_;
  std::vector<double> static_;
  std::vector<double> fs0_;  // static strut force per gear [force]
  timehist::Motion motion_;  // V(t), for the lift
  timehist::Lift lift_;      // the lift, an input of the loads and the synthesis
  double lift0_ = 0.0;       // its value in the statics, at t = 0 [force]
  mutable stream::Chunk inputs_;  // with lift: the load maps' inputs, strut forces then L
  std::vector<double> ft0_;  // static tire force per gear [force]
  long n_samples_;
  bool stop_on_[timehist::kEventKinds] = {};  // by EventKind: ends the run
  long output_rows_ = 0;
  StageSeconds stages_;
  stream::Chunk modal_, gear_;                // time history, every dt
  stream::Chunk modal_it_, gear_it_;          // iterative: one iteration window's, when shorter
  stream::Chunk modal_c_, gear_c_;            // the same on the synthesis grid (fd_dt > dt)
  stream::Chunk u_, syn_, load_modal_, fast_out_, out_;
  // The higher modes (load modes past the time history's) at the attachments: what the
  // iterative method's time history sees, or the decoupling estimate's shadow.
  bool iterative_ = false;
  std::unique_ptr<synth::HigherModes> hi_;
  std::unique_ptr<timehist::TimeHistory> shadow_;  // hybrid: the first correction's
  timehist::TimeHistoryState th_start_;            // iterative: the window's start
  // The window's steps: the iterative hybrid's second pass's, or the plain time history's
  // for the shadow (made within the window: nothing of it crosses to the next).
  timehist::StepRecord steps_;
  stream::Chunk hu_, hu_last_;                     // the higher modes' inputs: this pass's, the last
  stream::Chunk modal_s_, gear_s_;                 // the shadow's chunks
  std::vector<double> scale_;                      // iterative: per gear, the scale of the change [force]
  std::unique_ptr<Anderson> mix_;                  // iterative: the passes' acceleration
  bool cheap_passes_ = false;                      // iterative: early passes on the Hermite interpolant
  bool causal_first_ = false;                      // iterative: the first pass causal (HigherModes::follow())
  std::vector<double> mix_w_;                      // its weights (sample-major, as hu_'s rows)
  CouplingState coupling_;                         // its counters after the last window
};

}  // namespace taxidyn::run
