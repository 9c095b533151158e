#pragma once
// `taxidyn sweep SWEEP.toml`: the cases of a sweep file (config/sweep.hpp) run locally
// by worker processes or as a Slurm job array, each into its own directory, and one
// table of peaks over all of them.
//
// The sweep's directory:
//   sweep.json                 the sweep (file, hash) and its cases (id, labels, overrides)
//   cases/<id>/summary.json    the case's summary: results and inputs, no run facts
//   cases/<id>/history.csv     its load history (history = "csv"; .f64 for "f64")
//   cases/<id>/facts.json      how it ran: wall time, peak RSS, host
//   cases/<id>/exit.json       its exit status and, if it failed, the message
//   cases/<id>/log.txt         its log (stderr)
//   peaks.csv, peaks.json      per case and channel: max and min, time, gear positions,
//   envelope.csv               the other channels at that step; per channel the envelope
//   slurm/                     the Slurm jobs' logs
// A case is done when its summary is complete and records the case's config hash (and
// its history exists): a re-run sweep runs only what is not done.
#include <string>
#include <vector>

#include "taxidyn/config/sweep.hpp"

namespace taxidyn::sweep {

inline constexpr int kExitCasesFailed = 5;  // the sweep ran, but some cases failed

// The sweep was stopped by a signal (SIGINT, SIGTERM): the running cases stopped at a
// window boundary (not done: a re-run runs them again).
struct Interrupted {
  int signal;
};

struct SweepOptions {
  std::string file;                      // SWEEP.toml
  int jobs = 0;                          // worker processes; 0: the number of cores
  int shard = 0, shards = 1;             // --shard K/N: run the cases i with i % N == K only
  bool collect = false;                  // --collect: only merge the cases' summaries
  bool slurm = false;                    // --slurm: submit a job array (and a collect job)
  std::vector<std::string> sbatch_args;  // passed to every sbatch
  int slurm_tasks = 0;                   // array tasks; 0: min(cases to run, 64)
  bool wait = false;                     // --slurm: wait until the collect job has run
  bool progress = true;                  // progress lines on stderr
  bool share_models = true;              // one eigensolution per structure (--no-share: per case)
};

// Runs the sweep as asked: 0 when every case is done, kExitCasesFailed when some failed
// (recorded in their exit.json and in peaks.json); throws ConfigError for a bad sweep
// file, a case whose overrides its config refuses (naming the case), an output
// directory of another sweep, sbatch missing or refusing.
int runSweep(const SweepOptions& o);

// Merges the cases' summaries into peaks.csv, peaks.json and envelope.csv; the number of
// cases not done.
int collect(const config::SweepSpec& spec, const std::vector<config::SweepCase>& cases);

}  // namespace taxidyn::sweep
