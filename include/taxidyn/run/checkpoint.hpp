#pragma once
// Checkpoints: the whole engine state at a window boundary, written atomically, with
// a format version and a hash of the config, so a run killed at any moment resumes to
// output byte-identical to an uninterrupted run.
#include <cstdint>
#include <string>
#include <vector>

#include "taxidyn/run/simulation.hpp"
#include "taxidyn/stream/sink.hpp"
#include "taxidyn/stream/summary.hpp"

namespace taxidyn::run {

// 2: the summary's event counts. 3: its ride statistics and tire-force extremes.
// 4: its correlated rows (every channel and gear position at each channel's extremes).
// 5: the time history's counters. 6: the coupling with the higher modes (iterative
// hybrid; the hybrid's decoupling estimate). 9: the iterative hybrid's inputs at the two
// samples before the last one (CouplingState::u_before).
inline constexpr std::uint32_t kCheckpointVersion = 9;

struct Checkpoint {
  std::uint64_t config_hash = 0;             // of the config text and its overrides
  SimulationState state;                     // every stage's state
  std::vector<stream::ChannelStats> stats;   // the summary so far
  long samples = 0;                          // samples the summary has seen
  std::vector<stream::EventCount> events;    // the summary's event counts so far
  std::vector<stream::ExceedanceState> ride; // its ride statistics (an exceedance under way included)
  std::vector<stream::ChannelStats> tires;   // its tire-force extremes per gear
  stream::CorrelatedRows correlated;         // its correlated rows (none without a summary)
  stream::FatigueState fatigue;              // its fatigue counters and spectra (none without)
  std::vector<stream::SinkPosition> sinks;   // how far each sink had written
};

// FNV-1a 64 of the config file's bytes and the overrides (what decides the numbers).
std::uint64_t configHash(const std::string& config_path, const std::vector<std::string>& overrides);

// --checkpoint and --resume name a file, never a device, fifo or socket (a checkpoint is
// replaced by renaming and removed when the run completes, and reading a fifo would wait
// for a writer): throws ConfigError (file = path, key = `option`) before the run starts
// if `path` names one (itself or through symbolic links), or a directory.
void checkCheckpointPath(const std::string& path, const std::string& option);

// Writes `cp` to `path` under a temporary name and renames it into place (IoError for a
// device, fifo or socket: never written, renamed onto or removed).
void writeCheckpoint(const std::string& path, const Checkpoint& cp);
// Reads a checkpoint; throws ConfigError (file = path) if it is not one, is of
// another version, is damaged, or belongs to another config (hash differs).
Checkpoint readCheckpoint(const std::string& path, std::uint64_t expected_hash);

}  // namespace taxidyn::run
