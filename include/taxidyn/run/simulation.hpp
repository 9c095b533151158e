#pragma once
// The model built from a config and the loop that drives the stream:
// time history → loads → summary and sinks, one window at a time.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "taxidyn/config/config.hpp"
#include "taxidyn/loads/load_recovery.hpp"
#include "taxidyn/runway/profile.hpp"
#include "taxidyn/stream/sink.hpp"
#include "taxidyn/stream/summary.hpp"
#include "taxidyn/structure/modal_model.hpp"
#include "taxidyn/timehist/statics.hpp"
#include "taxidyn/timehist/time_history.hpp"

namespace taxidyn::run {

// The constant model of a run (ModalModel, gears, runway, motion).
struct Model {
  config::RunConfig cfg;
  structure::ModalModel modes;          // all modes of the beam
  timehist::StaticEquilibrium statics;  // static state, all modes
  runway::Profile runway;
};
// Throws ConfigError (file = cfg.file) when the model cannot be built.
Model buildModel(const config::RunConfig& cfg);

struct RunStats {
  long steps = 0;           // integration steps taken [-]
  long output_rows = 0;     // rows written to the sinks [-]
  long rhs_evaluations = 0; // right-hand-side evaluations of the time history [-]
  long split_steps = 0;     // steps split at runway breakpoints [-]
  double wall_seconds = 0;  // [s]
  long peak_rss_bytes = 0;  // [bytes]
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
  long totalSteps() const { return n_samples_ - 1; }

  // Runs to the end; sinks get every output row, the summary every sample.
  RunStats run(const std::vector<stream::Sink*>& sinks, stream::Summary* summary,
               const Progress& progress = {});

 private:
  // Output channels of the samples in `modal` and `gear`.
  void fillChannels(const stream::Chunk& modal, const stream::Chunk& gear,
                    stream::Chunk& out) const;
  const Model& m_;
  structure::ModalModel th_modes_;
  timehist::TimeHistory th_;
  loads::LoadRecovery loads_;
  std::vector<loads::GearQuantity> gear_q_;
  std::vector<std::string> names_, units_;
  std::vector<double> static_;
  long n_samples_;
  stream::Chunk modal_, gear_, out_;
};

}  // namespace taxidyn::run
