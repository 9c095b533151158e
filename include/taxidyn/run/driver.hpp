#pragma once
// The loop of a run as the CLI drives it: window after window through the stream,
// checkpoints on a wall-clock period, and a clean stop at a window boundary when
// asked (a signal).
#include <csignal>
#include <cstdint>
#include <string>
#include <vector>

#include "taxidyn/run/checkpoint.hpp"
#include "taxidyn/run/simulation.hpp"

namespace taxidyn::run {

struct DriveOptions {
  std::string checkpoint;          // checkpoint file, empty for none
  double checkpoint_every = -1.0;  // wall-clock seconds between checkpoints; < 0: only at a stop
  std::uint64_t config_hash = 0;   // recorded in every checkpoint
  const volatile std::sig_atomic_t* stop = nullptr;  // non-zero: stop at the next window boundary
  Progress progress;
};

enum class Outcome { Complete, Stopped };

// Runs from `st` to the end (sinks finished) or to a requested stop (sinks left for the
// caller to abandon; a checkpoint written first if one is configured). Numerical
// faults propagate as NumericalError with the sinks holding every complete window.
Outcome drive(Simulation& sim, SimulationState& st, const std::vector<stream::Sink*>& sinks,
              stream::Summary* summary, const DriveOptions& opt);

// The checkpoint of the current state (sinks flushed to their positions).
void checkpointNow(const SimulationState& st, const std::vector<stream::Sink*>& sinks,
                   const stream::Summary* summary, const DriveOptions& opt);

}  // namespace taxidyn::run
