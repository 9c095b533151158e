// The fighter-class reference aircraft (shared spec fighter-model.md): its configs
// against the spec's totals and "Sanity figures" (an independent implementation's), to
// the digits the spec gives; the full model against the half-model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "support/cli_helpers.hpp"
#include "support/config_error.hpp"
#include "support/run_helpers.hpp"
#include "taxidyn/structure/modal_model.hpp"
#include "taxidyn/structure/stick.hpp"

using namespace taxidyn;
using taxidyn::testing::sourceFile;
using taxidyn::testing::staticChannel;

namespace {

constexpr double kSprungWeight = 40771.5;  // [lbf], structure and masses
constexpr double kLift = 573.99;           // ½ρV²S·C_L at 810 in/s [lbf]

config::RunConfig half(const std::vector<std::string>& sets = {}) {
  return config::loadConfig(sourceFile("configs/fighter-class.toml"), sets);
}
config::RunConfig full(const std::vector<std::string>& sets = {}) {
  return config::loadConfig(sourceFile("configs/fighter-class-crater.toml"), sets);
}

double hz(double omega) { return omega / (2 * std::numbers::pi); }

int nodeIndex(const structure::StickParams& p, const std::string& name) {
  for (size_t k = 0; k < p.nodes.size(); ++k) {
    if (p.nodes[k].name == name) return static_cast<int>(k);
  }
  ADD_FAILURE() << "no node " << name;
  return 0;
}

// Frequencies [Hz] of the full model's flexible modes that are symmetric about y = 0:
// w and a equal at mirror nodes and b opposite (b = 0 on the centreline), to 1e-6 of
// the mode's norm.
std::vector<double> symmetricFrequencies(const structure::StickModel& s, const structure::ModeShapes& sh) {
  const structure::StickParams& p = s.params();
  std::vector<double> f;
  for (int j = 0; j < s.dofs(); ++j) {
    if (sh.kind[j] != structure::ModeKind::Flexible) continue;
    double anti = 0;
    for (size_t k = 0; k < p.nodes.size(); ++k) {
      const std::string& n = p.nodes[k].name;
      int m = static_cast<int>(k);  // the mirror node
      if (n.back() == 'R') m = nodeIndex(p, n.substr(0, n.size() - 1) + "L");
      if (n.back() == 'L') m = nodeIndex(p, n.substr(0, n.size() - 1) + "R");
      const int k0 = static_cast<int>(k);
      using structure::Dof;
      anti += std::pow(sh.phi(s.dof(k0, Dof::W), j) - sh.phi(s.dof(m, Dof::W), j), 2);
      anti += std::pow(sh.phi(s.dof(k0, Dof::A), j) - sh.phi(s.dof(m, Dof::A), j), 2);
      if (s.dof(k0, Dof::B) >= 0) anti += std::pow(sh.phi(s.dof(k0, Dof::B), j) + sh.phi(s.dof(m, Dof::B), j), 2);
    }
    if (std::sqrt(anti) < 1e-6 * sh.phi.col(j).norm()) f.push_back(hz(sh.omega(j)));
  }
  return f;
}

}  // namespace

TEST(Fighter, HalfModelTotalsAndRigidModesAreTheSpecs) {
  const structure::StickModel s(half().stick);
  const structure::ModeShapes sh = structure::solveModes(s);
  ASSERT_EQ(s.dofs(), 61);  // 20 fuselage nodes × (w, a), 7 wing nodes × (w, a, b)
  ASSERT_EQ(sh.kind[0], structure::ModeKind::Bounce);
  ASSERT_EQ(sh.kind[1], structure::ModeKind::Pitch);
  std::printf("fighter half-model: bounce %.6f lbf·s²/in, pitch %.6e lbf·s²·in, x_cg %.6f in\n", sh.gen_mass(0),
              sh.gen_mass(1), s.xcg());
  // Bounce: the whole aircraft's sprung mass, weight/g.
  EXPECT_NEAR(sh.gen_mass(0), kSprungWeight / 386.088, 1e-9 * sh.gen_mass(0));
  EXPECT_NEAR(sh.gen_mass(0), 105.6016, 0.00005);
  EXPECT_NEAR(sh.gen_mass(1), 1.6428e6, 50.0);  // about the cg, the five digits given
  EXPECT_NEAR(s.xcg(), 417.910, 0.0005);
  const run::Model m = run::buildModel(half());
  EXPECT_NEAR(m.modes.weight, kSprungWeight, 1e-9 * kSprungWeight);
}

TEST(Fighter, HalfModelFirstFlexibleFrequenciesAreTheSpecs) {
  const structure::StickModel s(half().stick);
  const structure::ModeShapes sh = structure::solveModes(s);
  ASSERT_EQ(sh.kind[2], structure::ModeKind::Flexible);
  std::printf("fighter half-model: first flexible %.5f %.5f %.5f %.5f Hz\n", hz(sh.omega(2)), hz(sh.omega(3)),
              hz(sh.omega(4)), hz(sh.omega(5)));
  EXPECT_NEAR(hz(sh.omega(2)), 6.377, 0.0005);  // first wing bending
  EXPECT_NEAR(hz(sh.omega(3)), 8.353, 0.0005);  // first fuselage bending
  EXPECT_NEAR(hz(sh.omega(4)), 15.33, 0.005);   // wing torsion with second fuselage bending
}

TEST(Fighter, HalfModelStaticsAreTheSpecsForAnyNumberOfModes) {
  // Two gear stations: the statics are determinate, the same in 7, 12 or all 61 modes.
  for (int p : {7, 12, 61}) {
    const run::Model m = run::buildModel(half({"analysis.th_modes=" + std::to_string(p)}));
    ASSERT_EQ(m.cfg.gears.size(), 2u);
    const gear::GearStatic& nose = m.statics.gears[0];
    const gear::GearStatic& main = m.statics.gears[1];
    std::printf("fighter, %d modes: lift %.4f, nose %.4f lbf %.5f in, main %.4f lbf %.5f in\n", p,
                m.statics.lift, nose.load, nose.stroke, main.load, main.stroke);
    EXPECT_NEAR(m.statics.lift, kLift, 0.005) << p;
    EXPECT_NEAR(nose.load, 4149.60, 0.005) << p;
    EXPECT_NEAR(nose.stroke, 8.512, 0.0005) << p;
    EXPECT_NEAR(main.load, 18023.95, 0.005) << p;  // one main; it stands for two
    EXPECT_NEAR(main.stroke, 8.321, 0.0005) << p;
    // Strut forces sum to the sprung weight minus the lift (the main counts twice).
    EXPECT_NEAR(nose.load + 2 * main.load, kSprungWeight - m.statics.lift, 1e-9 * kSprungWeight) << p;
    EXPECT_NEAR(nose.load + 2 * main.load, kSprungWeight - kLift, 0.01) << p;
  }
}

TEST(Fighter, HalfModelWingRootStaticShearIsTheSpecs) {
  const run::Model m = run::buildModel(half());
  const run::Simulation sim(m);
  const double v = staticChannel(sim, "wing_root_V.fs");
  std::printf("fighter: static wing root V %.3f (md %.3f) lbf, M %.1f lbf·in, T %.1f lbf·in; fuselage V %.2f lbf, M %.1f lbf·in\n",
              v, staticChannel(sim, "wing_root_V.md"), staticChannel(sim, "wing_root_M.fs"),
              staticChannel(sim, "wing_root_T.fs"), staticChannel(sim, "fuselage_V.fs"),
              staticChannel(sim, "fuselage_M.fs"));
  EXPECT_NEAR(v, -12988.0, 0.5);
  // By hand: the outboard wing's weight (elements 2260.25, masses 2950) less its lift
  // (0.608509 of half the lift) and the main gear's strut force.
  const double lift_out = 0.608509 * 0.5 * m.statics.lift;
  EXPECT_NEAR(v, 2260.25 + 2950.0 - lift_out - m.statics.gears[1].load, 1e-6 * std::abs(v));
  EXPECT_EQ(staticChannel(sim, "pilot.acc_g"), 0.0);
  EXPECT_EQ(staticChannel(sim, "cg.acc_g"), 0.0);
}

TEST(Fighter, FullModelMatchesTheHalfModelsSymmetricFiguresAndMirrors) {
  const config::RunConfig fc = full();
  const structure::StickModel fs(fc.stick), hs(half().stick);
  // Node order F1–F20, W1R–W7R, W1L–W7L; every wing element runs outboard (|y| grows).
  ASSERT_EQ(fs.nodes(), 34);
  for (int k = 0; k < 20; ++k) EXPECT_EQ(fc.stick.nodes[k].name, "F" + std::to_string(k + 1));
  for (int k = 0; k < 7; ++k) {
    EXPECT_EQ(fc.stick.nodes[20 + k].name, "W" + std::to_string(k + 1) + "R");
    EXPECT_EQ(fc.stick.nodes[27 + k].name, "W" + std::to_string(k + 1) + "L");
  }
  for (const auto& e : fc.stick.elements) {
    const auto &a = fc.stick.nodes[e.a], &b = fc.stick.nodes[e.b];
    if (a.y == 0 && b.y == 0) {
      EXPECT_GT(b.x, a.x) << e.name;
    } else {
      EXPECT_GT(std::abs(b.y), std::abs(a.y)) << e.name;
    }
  }
  const structure::ModeShapes fsh = structure::solveModes(fs), hsh = structure::solveModes(hs);
  EXPECT_NEAR(fsh.gen_mass(0), hsh.gen_mass(0), 1e-12 * hsh.gen_mass(0));
  EXPECT_NEAR(fsh.gen_mass(1), hsh.gen_mass(1), 1e-9 * hsh.gen_mass(1));
  const std::vector<double> sym = symmetricFrequencies(fs, fsh);
  ASSERT_EQ(sym.size(), 59u);  // the half-model's flexible modes
  double worst = 0;
  for (int j = 0; j < 59; ++j) {
    const double fh = hz(hsh.omega(j + 2)), rel = std::abs(sym[j] - fh) / fh;
    worst = std::max(worst, rel);
    EXPECT_NEAR(sym[j], fh, 1e-9 * fh) << j;
  }
  std::printf("fighter full model: symmetric frequencies against the half-model's, largest difference %.3e (all 59)\n",
              worst);

  // Statics (three gears, not on one line: determinate): the half-model's per gear.
  const run::Model hm = run::buildModel(half()), fm = run::buildModel(fc);
  ASSERT_EQ(fc.gears.size(), 3u);
  ASSERT_EQ(fc.gears[1].name, "main_l");
  ASSERT_EQ(fc.gears[2].name, "main_r");
  const double w = kSprungWeight;
  EXPECT_NEAR(fm.statics.lift, hm.statics.lift, 1e-12 * hm.statics.lift);
  EXPECT_NEAR(fm.statics.gears[0].load, hm.statics.gears[0].load, 1e-9 * w);
  EXPECT_NEAR(fm.statics.gears[1].load, hm.statics.gears[1].load, 1e-9 * w);
  EXPECT_NEAR(fm.statics.gears[2].load, hm.statics.gears[1].load, 1e-9 * w);
  EXPECT_NEAR(fm.statics.gears[1].stroke, hm.statics.gears[1].stroke, 1e-9);
  EXPECT_NEAR(fm.statics.gears[0].stroke, hm.statics.gears[0].stroke, 1e-9);

  // Cut loads at t = 0: left = right (T opposite: both wings' elements run outboard);
  // by force summation (the statics' exact loads, whatever the modes) each the
  // half-model's, the mid-fuselage cut the whole aircraft's in both.
  const run::Simulation hsim(hm), fsim(fm);
  for (const char* rec : {"md", "fs"}) {
    const std::string r = rec;
    for (const char* ld : {"V", "M", "T"}) {
      const std::string l = ld;
      const double left = staticChannel(fsim, "wing_root_l_" + l + "." + r);
      const double right = staticChannel(fsim, "wing_root_r_" + l + "." + r);
      const double h = staticChannel(hsim, "wing_root_" + l + "." + r);
      const double tol = 1e-7 * std::max(std::abs(h), 1e3);
      EXPECT_NEAR(left, l == "T" ? -right : right, tol) << l << "." << r;
      if (r == "fs") {
        EXPECT_NEAR(right, h, tol) << l << "." << r;
      }
    }
    if (r == "md") continue;  // md: 12 symmetric modes against 13 with roll and antisymmetric ones
    for (const char* ld : {"V", "M"}) {
      const std::string c = std::string("fuselage_") + ld + "." + r;
      const double h = staticChannel(hsim, c);
      EXPECT_NEAR(staticChannel(fsim, c), h, 1e-7 * std::max(std::abs(h), 1e3)) << c;
    }
  }
}

TEST(Fighter, TheStudysRunsEndAtTenSecondsAndTheCraterIsSymmetricUntilTheLeftMainMeetsIt) {
  const taxidyn::testing::MemorySink h = taxidyn::testing::runToMemory(half());
  ASSERT_EQ(h.rows.size(), 5001u);  // 10 s every 0.002 s, t = 0 included
  EXPECT_NEAR(h.rows.back()[0], 10.0, 1e-12);
  // The mat: the mains climb it 1272 + 276 in after the start, at t = 1.911 s.
  const int main = h.column("main.strut_force");
  double peak = 0;
  for (const auto& r : h.rows) peak = std::max(peak, r[main]);
  std::printf("fighter over the AM-2 mat: main strut force peak %.1f lbf\n", peak);
  EXPECT_GT(peak, 18023.95 + 1000.0);

  const taxidyn::testing::MemorySink c = taxidyn::testing::runToMemory(full());
  const int l = c.column("main_l.strut_force"), r = c.column("main_r.strut_force");
  const int vl = c.column("wing_root_l_V.fs"), vr = c.column("wing_root_r_V.fs");
  const double t_meet = (1272.0 + 276.0) / 810.0;  // the left main reaches the crater [s]
  double before = 0, after = 0;
  for (const auto& row : c.rows) {
    const double d = std::abs(row[l] - row[r]) + std::abs(row[vl] - row[vr]);
    double& worst = row[0] < t_meet - 0.01 ? before : after;
    worst = std::max(worst, d);
  }
  std::printf("fighter crater: left - right before the crater %.3e lbf, after %.1f lbf\n", before, after);
  EXPECT_LT(before, 1e-6 * 18023.95);  // flat runway, both sides at rest
  EXPECT_GT(after, 1000.0);            // the bump under the left main only
}

// Issue 13's statics test: on a flat runway at constant speed (constant lift) every
// channel stays at its static value, to 1e-9 of (1 + |value|).
TEST(Fighter, FlatRunwayStaysStatic) {
  const config::RunConfig cfg = half({"runway.mat.height=0.0", "motion.duration=1.0"});
  const run::Model m = run::buildModel(cfg);
  const run::Simulation sim(m);
  const taxidyn::testing::MemorySink out = taxidyn::testing::runToMemory(cfg);
  double worst = 0;
  for (const auto& row : out.rows) {
    for (size_t c = 1; c < row.size(); ++c) {
      const double s = sim.staticValues()[c - 1];
      worst = std::max(worst, std::abs(row[c] - s) / (1.0 + std::abs(s)));
    }
  }
  EXPECT_LT(worst, 1e-9);
}

// The half-model and the full model over the symmetric AM-2 mat, each direct with all
// its modes (61 and 102): the full model's antisymmetric modes stay unexcited, and the
// two give the same response to round-off: each main gear's strut force, the nose's,
// and each wing root's fs shear and moment, to 1e-9 of their range over the run.
TEST(Fighter, HalfAndFullModelsGiveTheSameSymmetricResponse) {
  const std::vector<std::string> direct{"analysis.method=time-history", "motion.duration=4.0"};
  std::vector<std::string> h_sets = direct, f_sets = direct;
  h_sets.push_back("analysis.th_modes=61");
  f_sets.insert(f_sets.end(), {"analysis.th_modes=102", "runway.crater.height=0.0", "runway.mat.type=am2",
                               "runway.mat.start=1272.0", "runway.mat.length=936.0", "runway.mat.ramp=48.0",
                               "runway.mat.height=1.5"});
  const taxidyn::testing::MemorySink h = taxidyn::testing::runToMemory(half(h_sets));
  const taxidyn::testing::MemorySink f = taxidyn::testing::runToMemory(full(f_sets));
  ASSERT_EQ(h.rows.size(), f.rows.size());
  const std::vector<std::pair<std::string, std::vector<std::string>>> pairs{
      {"nose.strut_force", {"nose.strut_force"}},
      {"main.strut_force", {"main_l.strut_force", "main_r.strut_force"}},
      {"wing_root_V.fs", {"wing_root_l_V.fs", "wing_root_r_V.fs"}},
      {"wing_root_M.fs", {"wing_root_l_M.fs", "wing_root_r_M.fs"}},
      {"fuselage_M.fs", {"fuselage_M.fs"}}};
  for (const auto& [hn, fns] : pairs) {
    const int hc = h.column(hn);
    ASSERT_GT(hc, 0) << hn;
    double lo = 1e300, hi = -1e300;
    for (const auto& r : h.rows) {
      lo = std::min(lo, r[hc]);
      hi = std::max(hi, r[hc]);
    }
    for (const std::string& fn : fns) {
      const int fc = f.column(fn);
      ASSERT_GT(fc, 0) << fn;
      double worst = 0;
      for (size_t i = 0; i < h.rows.size(); ++i) worst = std::max(worst, std::abs(h.rows[i][hc] - f.rows[i][fc]));
      std::printf("%s vs %s: %.3e of range %.5g\n", hn.c_str(), fn.c_str(), worst / (hi - lo), hi - lo);
      EXPECT_LT(worst, 1e-9 * (hi - lo)) << hn << " vs " << fn;
    }
  }
}

// The statics' moment balance about the cg: x_cg summed here from the config's masses
// (elements at their midpoints, lumped masses at their arms; the half-model holds half of
// every item, the centreline's halved and one wing of two), 417.910 in by the spec; the nose gear at x = 170, both mains
// and every lift share at x = 446. Residual to 1e-9 of weight × wheelbase.
TEST(Fighter, StaticGearLoadsBalanceTheMomentAboutTheCg) {
  const config::RunConfig cfg = half();
  const auto& st = cfg.stick;
  double mass = 0, first = 0;
  for (const auto& e : st.elements) {
    const auto &a = st.nodes[e.a], &b = st.nodes[e.b];
    const double m_e = e.mass_per_length * std::hypot(b.x - a.x, b.y - a.y);
    mass += m_e;
    first += m_e * 0.5 * (a.x + b.x);
  }
  for (const auto& lm : st.masses) {
    mass += lm.mass;
    first += lm.mass * (st.nodes[lm.node].x + lm.dx);
  }
  const double x_cg = first / mass;
  EXPECT_NEAR(x_cg, 417.910, 5e-4);
  EXPECT_NEAR(2.0 * mass * st.gravity, kSprungWeight, 1e-9 * kSprungWeight);
  const run::Model m = run::buildModel(cfg);
  const double nose = m.statics.gears[0].load, main = m.statics.gears[1].load;
  const double moment = nose * (170.0 - x_cg) + 2.0 * main * (446.0 - x_cg) + m.statics.lift * (446.0 - x_cg);
  EXPECT_NEAR(moment, 0.0, 1e-9 * kSprungWeight * 276.0);
  EXPECT_NEAR(nose + 2.0 * main + m.statics.lift, kSprungWeight, 1e-9 * kSprungWeight);
}

// The terms of the wing root's fs (cut components = true), each against what it must
// be: the sum of the terms is the fs channel (1e-12 of its range); the gear term of V is
// minus the main strut force (the gear sits on the wing: 1e-12 of its range); the weight
// term is g times the wing's mass outboard of the cut, summed here from the config
// (elements WE2–WE7 and the masses at W2–W7), and the lift term minus the wing's share of
// the lift (half the fractions at W2–W7, a half-model's wing node standing for both),
// both to 1e-9 relative and constant; at rest the inertia and damping terms are zero
// (1e-9 of the range of fs).
TEST(Fighter, WingRootForceSummationTermsAreItsGearInertiaWeightAndLift) {
  const config::RunConfig cfg = half({"motion.duration=4.0"});
  const taxidyn::testing::MemorySink out = taxidyn::testing::runToMemory(cfg);
  const auto& st = cfg.stick;
  auto wingNode = [&](int k) {
    const std::string& n = st.nodes[k].name;
    return n.size() == 2 && n[0] == 'W' && n[1] >= '2' && n[1] <= '7';
  };
  double mass = 0, share = 0;
  for (const auto& e : st.elements) {
    if (e.name.size() == 3 && e.name.rfind("WE", 0) == 0 && e.name[2] >= '2' && e.name[2] <= '7')
      mass += e.mass_per_length * std::hypot(st.nodes[e.b].x - st.nodes[e.a].x, st.nodes[e.b].y - st.nodes[e.a].y);
  }
  for (const auto& lm : st.masses) {
    if (wingNode(lm.node)) mass += lm.mass;
  }
  for (size_t k = 0; k < cfg.lift.nodes.size(); ++k) {
    if (wingNode(cfg.lift.nodes[k])) share += 0.5 * cfg.lift.fractions[k];
  }
  const int main = out.column("main.strut_force");
  for (const std::string cut : {"wing_root_V.fs", "wing_root_M.fs"}) {
    const int fs = out.column(cut), gear = out.column(cut + ".gear"), inertia = out.column(cut + ".inertia"),
              damping = out.column(cut + ".damping"), weight = out.column(cut + ".weight"),
              lift = out.column(cut + ".lift");
    ASSERT_GT(fs, 0);
    ASSERT_EQ(gear, fs + 1);
    ASSERT_EQ(lift, fs + 5);
    double lo = 1e300, hi = -1e300, sum = 0, opposite = 0, mlo = 1e300, mhi = -1e300;
    for (const auto& r : out.rows) {
      lo = std::min(lo, r[fs]);
      hi = std::max(hi, r[fs]);
      mlo = std::min(mlo, r[main]);
      mhi = std::max(mhi, r[main]);
      sum = std::max(sum, std::abs(r[gear] + r[inertia] + r[damping] + r[weight] + r[lift] - r[fs]));
      opposite = std::max(opposite, std::abs(r[gear] + r[main]));
    }
    EXPECT_LT(sum, 1e-12 * (hi - lo)) << cut;
    EXPECT_LT(std::abs(out.rows[0][inertia]), 1e-9 * (hi - lo)) << cut;
    EXPECT_LT(std::abs(out.rows[0][damping]), 1e-9 * (hi - lo)) << cut;
    for (const auto& r : out.rows) {
      EXPECT_EQ(r[weight], out.rows[0][weight]);
      EXPECT_EQ(r[lift], out.rows[0][lift]);
    }
    if (cut == "wing_root_V.fs") {
      EXPECT_LT(opposite, 1e-12 * (mhi - mlo));
      EXPECT_NEAR(out.rows[0][weight], mass * st.gravity, 1e-9 * mass * st.gravity);
      EXPECT_NEAR(out.rows[0][lift], -share * kLift, 1e-4 * kLift);  // kLift to 5 digits
    }
  }
}

// components = true without fs recovery: exit 2 naming the key.
TEST(Fighter, ForceSummationTermsWithoutFsAreRefused) {
  const ConfigError e = taxidyn::testing::configErrorOf([] { half({"output.recovery=[\"md\"]"}); });
  EXPECT_EQ(e.key(), "cut.wing_root_M.components");
  EXPECT_NE(e.detail().find("\"fs\" in output.recovery"), std::string::npos) << e.detail();
}
