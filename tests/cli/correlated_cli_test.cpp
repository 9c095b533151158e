// Correlated loads in the run summary (at_min, at_max): with every integration step an
// output row, the values the summary gives at each channel's extreme are that row's, bit
// for bit, and each gear's position is where that gear was at the extreme's time.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/cli_helpers.hpp"
#include "taxidyn/config/config.hpp"
#include "taxidyn/timehist/motion.hpp"

namespace {

namespace fs = std::filesystem;
using taxidyn::testing::slurp;

}  // namespace

TEST(CorrelatedCli, TheValuesAtEachExtremeAreThoseOfTheOutputRowAtItsTime) {
  const std::string ref = taxidyn::testing::referenceConfigFile();
  const std::vector<std::string> sets{"motion.duration=5.0", "analysis.output_dt=0.00025"};  // = analysis.dt
  const taxidyn::config::RunConfig cfg = taxidyn::config::loadConfig(ref, sets);
  ASSERT_EQ(cfg.analysis.output_dt, cfg.analysis.dt);
  ASSERT_EQ(cfg.motion.acceleration, 0.0);  // constant speed: x = x0 + V·t
  const std::vector<double> x0 = taxidyn::timehist::gearStartPositions(cfg.gears, cfg.motion);

  for (const char* method : {"hybrid", "time-history"}) {
    const fs::path d = taxidyn::testing::scratchDir("taxidyn_correlated_");
    std::string args = "run '" + ref + "' -q -o '" + (d / "out.csv").string() + "' --summary '" +
                       (d / "summary.json").string() + "' --set analysis.method=" + method;
    for (const std::string& s : sets) args += " --set " + s;
    const auto r = taxidyn::testing::runTaxidyn(d, args);
    ASSERT_EQ(r.status, 0) << r.err;
    const taxidyn::testing::CsvColumns csv = taxidyn::testing::readCsvColumns(d / "out.csv");
    const nlohmann::json s = nlohmann::json::parse(slurp(d / "summary.json"));
    const std::vector<double>& time = csv["time"];
    ASSERT_EQ(static_cast<long>(time.size()), s["samples"].get<long>()) << "every step a row";

    // The values follow channel_order: the output's columns after time.
    const auto order = s["channel_order"].get<std::vector<std::string>>();
    ASSERT_EQ(order, std::vector<std::string>(csv.names.begin() + 1, csv.names.end()));
    ASSERT_GE(order.size(), 12u);
    int checked = 0;
    for (const std::string& name : order) {
      const auto& ch = s["channels"][name];
      for (const char* ext : {"min", "max"}) {
        const double t = ch[std::string("t_") + ext].get<double>();
        const auto& at = ch[std::string("at_") + ext];
        // The row at that time: the first row of the extreme value (ties keep the first).
        size_t row = 0;
        while (row < time.size() && time[row] != t) ++row;
        ASSERT_LT(row, time.size()) << method << " " << name << " " << ext << " at t = " << t;
        const double v = ch[ext].get<double>();
        EXPECT_EQ(csv[name][row], v) << method << " " << name << " " << ext;
        for (size_t k = 0; k < row; ++k) {
          ASSERT_TRUE(std::string(ext) == "min" ? csv[name][k] > v : csv[name][k] < v)
              << method << " " << name << " " << ext << ": an equal or beyond value before, row " << k;
        }
        // Every channel's value at that row, exactly (tolerance 0: both are the same
        // double printed shortest round-trip).
        const auto values = at["values"].get<std::vector<double>>();
        ASSERT_EQ(values.size(), order.size());
        for (size_t k = 0; k < order.size(); ++k) {
          EXPECT_EQ(values[k], csv[order[k]][row]) << method << " " << name << " " << ext << ": " << order[k];
        }
        // Every gear of the run, at its runway position x0 + V·t (the same operations:
        // tolerance 0).
        ASSERT_EQ(at["x"].size(), cfg.gears.size());
        for (size_t g = 0; g < cfg.gears.size(); ++g) {
          EXPECT_EQ(at["x"][cfg.gears[g].name].get<double>(), x0[g] + cfg.motion.speed * t)
              << method << " " << name << " " << ext << ": gear " << cfg.gears[g].name;
        }
        ++checked;
      }
    }
    EXPECT_EQ(checked, 2 * static_cast<int>(order.size()));
    // Not all at the start: the mat makes the extremes (nose on it from t = 2.41 s).
    EXPECT_GT(s["channels"]["nose.tire_force"]["t_max"].get<double>(), 2.4);
    fs::remove_all(d);
  }
}
