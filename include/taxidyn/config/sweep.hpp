#pragma once
// A sweep file (SWEEP.toml): a base config, axes of overrides, and where the cases go.
// Read and expanded here; run by the sweep stage (include/taxidyn/sweep/sweep.hpp).
//
//   base = "reference-beam-am2.toml"     # relative to the sweep file
//   output = "out/speeds"                # the sweep's directory, relative to the sweep file
//   history = "csv"                      # each case's load history: "csv", "f64", "none"
//   combine = "product"                  # axes crossed ("product") or all zipped ("zip")
//   set = { "motion.duration" = 4.0 }    # overrides of every case
//   [[axis]]
//   key = "motion.speed"                 # any key path --set takes
//   values = [600.0, 700.0]              # or range = {from, to, count} (or step), or
//                                        # seeds = {first, count}
//   [[axis]]
//   name = "weight"
//   scale = ["structure.weight"]         # keys multiplied by each of `values`
//   values = [0.9, 1.0, 1.1]
//   [[axis]]
//   name = "variant"
//   cases = [{name = "soft", set = {"gear.main.tire_stiffness" = 12000.0}}]
//   group = "g"                          # axes of one group are zipped, groups crossed
#include <cstdint>
#include <string>
#include <vector>

namespace taxidyn::config {

// One value of an axis: its label (in tables and plots) and the overrides it makes.
struct AxisValue {
  std::string label;               // "600", "1.1", "soft"
  std::vector<std::string> sets;   // KEY=VALUE overrides
  bool numeric = false;            // label is a number (plots use it as an abscissa)
};

struct Axis {
  std::string name;                // column name in the table of peaks
  std::string group;               // zipped with the axes of the same group
  std::vector<AxisValue> values;
};

enum class HistoryFormat { Csv, F64, None };

struct SweepSpec {
  std::string file;                // the sweep file
  std::string base;                // the base config, as an absolute path
  std::string output;              // the sweep's directory, as an absolute path
  HistoryFormat history = HistoryFormat::Csv;
  std::vector<std::string> sets;   // overrides of every case (before the axes')
  std::vector<Axis> axes;
  std::uint64_t hash = 0;          // of the sweep file's text and the base config's
};

// One case: its id (case-0001, ...), each axis's label, and its overrides in order
// (the sweep's, then each axis's).
struct SweepCase {
  int index = 0;                    // 0-based, in expansion order
  std::string id;
  std::vector<std::string> labels;  // per axis
  std::vector<std::string> sets;
};

// Reads and checks a sweep file: throws ConfigError naming the file, the key and what
// was expected (an empty axis, zipped axes of different lengths, a scale key the base
// config does not have, ...).
SweepSpec loadSweep(const std::string& path);

// The cases: groups crossed in the order of their first axis (the first slowest),
// axes of a group zipped.
std::vector<SweepCase> expandCases(const SweepSpec& s);

}  // namespace taxidyn::config
