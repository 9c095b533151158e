// Load recovery: md and fs against exact element end forces and hand statics.
#include <gtest/gtest.h>

#include <cmath>

#include "support/run_helpers.hpp"
#include "taxidyn/loads/load_recovery.hpp"

using namespace taxidyn;

namespace {

constexpr double kWeight = 55296.0;
constexpr double kW = 46.08;                        // weight per length
constexpr double kRnose = kWeight * 200.0 / 700.0;  // rigid-body statics
constexpr double kRmain = kWeight * 500.0 / 700.0;

// Every cut a beam has: shear and moment just fore and just aft of every node.
std::vector<loads::CutParams> allCuts(int nodes) {
  std::vector<loads::CutParams> cuts;
  for (int k = 0; k < nodes; ++k) {
    for (auto side : {loads::CutSide::Fore, loads::CutSide::Aft}) {
      if ((side == loads::CutSide::Fore && k == 0) || (side == loads::CutSide::Aft && k == nodes - 1)) continue;
      for (auto load : {loads::CutLoad::Shear, loads::CutLoad::Moment}) {
        cuts.push_back({"c" + std::to_string(cuts.size()), k, side, load});
      }
    }
  }
  return cuts;
}

double staticChannel(const run::Simulation& sim, const std::string& name) {
  for (size_t c = 0; c < sim.channelNames().size(); ++c) {
    if (sim.channelNames()[c] == name) return sim.staticValues()[c];
  }
  ADD_FAILURE() << "no channel " << name;
  return NAN;
}

}  // namespace

TEST(LoadRecovery, ForceSummationEqualsExactElementForcesWithAllModes) {
  const run::Model m = run::buildModel(taxidyn::testing::referenceConfig());
  const int p = m.modes.modes();
  const auto& beam = m.modes.beam;
  const double dt = 0.00025;
  timehist::TimeHistory th(m.modes, m.cfg.gears, m.statics, m.runway, m.cfg.motion, dt);
  std::vector<int> gear_nodes;
  for (const auto& g : m.cfg.gears) gear_nodes.push_back(g.node);
  const std::vector<loads::CutParams> cuts = allCuts(beam.nodes());
  loads::OutputParams out;
  out.recovery = {loads::Recovery::ForceSummation};
  const loads::LoadRecovery rec(m.modes, gear_nodes, cuts, out);

  const int w = 2000;
  stream::Chunk modal(w, 3 * p, dt), gear(w, 4 * th.gears(), dt), y(w, rec.channels(), dt);
  timehist::TimeHistoryState st = th.initialState();
  double worst = 0, scale = 0, jump_err = 0;
  const Eigen::VectorXd c2 = 2.0 * m.modes.zeta.cwiseProduct(m.modes.omega);
  while (st.step < 20000) {  // 5 s: the nose gear over the mat's ramps and top
    th.process(st, w, modal, gear);
    rec.apply(modal, gear, y, 0);
    for (int i = 0; i < w; i += 50) {
      const Eigen::VectorXd q = modal.data.row(i).segment(0, p).transpose();
      const Eigen::VectorXd qd = modal.data.row(i).segment(p, p).transpose();
      const Eigen::VectorXd qdd = modal.data.row(i).segment(2 * p, p).transpose();
      const Eigen::VectorXd u = m.modes.phi * q, udd = m.modes.phi * qdd;
      for (size_t c = 0; c < cuts.size(); ++c) {
        const double exact = loads::cutValue(cuts[c], loads::elementEndForces(beam, loads::cutElement(cuts[c]), u, udd));
        worst = std::max(worst, std::abs(y.data(i, c) - exact));
        scale = std::max(scale, std::abs(exact));
      }
      // Shear just fore minus just aft of the main-gear node: strut force less the node's damping force.
      const int node = m.cfg.gears[1].node;
      const Eigen::VectorXd cu = beam.M() * (m.modes.phi * c2.cwiseProduct(qd));
      double v_fore = NAN, v_aft = NAN;
      for (size_t c = 0; c < cuts.size(); ++c) {
        if (cuts[c].node != node || cuts[c].load != loads::CutLoad::Shear) continue;
        (cuts[c].side == loads::CutSide::Fore ? v_fore : v_aft) = y.data(i, c);
      }
      jump_err = std::max(jump_err, std::abs((v_fore - v_aft) - (gear.data(i, 1) - cu(beam.wDof(node)))));
    }
  }
  std::printf("fs vs exact f_e, 26 modes: max error %.3e of max |load| %.3e\n", worst, scale);
  EXPECT_LT(worst, 1e-9 * scale);
  EXPECT_LT(jump_err, 1e-9 * kWeight);
}

TEST(LoadRecovery, ForceSummationStaticsEqualHandStaticsForAnyModeCount) {
  for (int p : {4, 8, 14, 26}) {
    const run::Model m = run::buildModel(taxidyn::testing::referenceConfig({"analysis.method=time-history", "analysis.th_modes=" + std::to_string(p)}));
    const run::Simulation sim(m);
    // Free bodies fore of the cuts: weight of their elements against the nose reaction.
    EXPECT_NEAR(staticChannel(sim, "V9_fore.fs"), 8 * 4608.0 - kRnose, 1e-9 * kWeight) << p;
    EXPECT_NEAR(staticChannel(sim, "V5_aft.fs"), 4 * 4608.0 - kRnose, 1e-9 * kWeight) << p;
    EXPECT_NEAR(staticChannel(sim, "M4_aft.fs"), kRnose * 200.0 - kW * 300.0 * 300.0 / 2, 1e-9 * kWeight * 1200) << p;
    EXPECT_NEAR(staticChannel(sim, "main.strut_force"), kRmain, 1e-9 * kWeight);
    EXPECT_NEAR(staticChannel(sim, "nose.strut_force"), kRnose, 1e-9 * kWeight);
  }
}

TEST(LoadRecovery, ModeDisplacementStaticsMatchTheSpecTruncations) {
  // Spec §6a: node-9 shear by md is 5283, 10150, 15967, 18761 for p = 4, 8, 14, 26.
  const std::vector<std::pair<int, double>> cases{{4, 5283}, {8, 10150}, {14, 15967}, {26, 18761}};
  for (auto [p, v] : cases) {
    const run::Model m = run::buildModel(taxidyn::testing::referenceConfig({"analysis.method=time-history", "analysis.th_modes=" + std::to_string(p)}));
    const run::Simulation sim(m);
    EXPECT_NEAR(staticChannel(sim, "V9_fore.md"), v, 0.5) << p << " modes";
  }
}

TEST(LoadRecovery, ModeDisplacementMissesTheCutElementsOwnWeightWithAllModes) {
  // md omits m_e·g_e of the cut element: wL/2 in shear, wL²/12 in moment (spec §6).
  const run::Model m = run::buildModel(taxidyn::testing::referenceConfig({"analysis.method=time-history", "analysis.th_modes=26"}));
  const run::Simulation sim(m);
  const double L = 100.0;
  EXPECT_NEAR(staticChannel(sim, "V9_fore.fs") - staticChannel(sim, "V9_fore.md"), kW * L / 2, 1e-6);
  EXPECT_NEAR(staticChannel(sim, "V5_aft.fs") - staticChannel(sim, "V5_aft.md"), -kW * L / 2, 1e-6);
  EXPECT_NEAR(staticChannel(sim, "M4_aft.fs") - staticChannel(sim, "M4_aft.md"), -kW * L * L / 12, 1e-4);
}
