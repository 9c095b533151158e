// Any airframe through the whole stream: the beam as a stick model, any number of
// gears (statics, flat runway), half-models against full models, runway tracks.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/cli_helpers.hpp"
#include "support/run_helpers.hpp"
#include "taxidyn/common/error.hpp"

using namespace taxidyn;
using taxidyn::testing::MemorySink;

namespace {

using taxidyn::testing::sourceFile;

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

using taxidyn::testing::maxRelDiff;

// The reference config with its [structure] written as a stick model: nodes N1..N13,
// elements E1..E12 (weight per length 4608/100), cuts on elements.
std::string referenceAsStick() {
  std::string text = slurp(taxidyn::testing::referenceConfigPath());
  const size_t a = text.find("[structure]"), b = text.find("[gear.nose]");
  std::string st = "[structure]\ntype = \"stick\"\ndamping = 0.02\nnodes = [\n";
  for (int k = 0; k < 13; ++k) st += "  { name = \"N" + std::to_string(k + 1) + "\", x = " + std::to_string(100 * k) + ".0 },\n";
  st += "]\nelements = [\n";
  for (int e = 0; e < 12; ++e)
    st += "  { name = \"E" + std::to_string(e + 1) + "\", from = \"N" + std::to_string(e + 1) + "\", to = \"N" +
          std::to_string(e + 2) + "\", ei = 2.9e9, weight_per_length = 46.08 },\n";
  st += "]\n\n";
  text = text.substr(0, a) + st + text.substr(b);
  // Cuts: aft of node a is element a at its fore end (free body: the node's side, the
  // fore part); fore of node b is element b−1 at its aft end (free body: that element's side).
  const size_t c = text.find("[cut.M4_aft]"), d = text.find("[output]");
  text = text.substr(0, c) +
         "[cut.M4_aft]\nelement = \"E4\"\nnode = \"N4\"\nfree_body = \"node\"\nload = \"moment\"\n\n"
         "[cut.V5_aft]\nelement = \"E5\"\nnode = \"N5\"\nfree_body = \"node\"\nload = \"shear\"\n\n"
         "[cut.V9_fore]\nelement = \"E8\"\nnode = \"N9\"\nfree_body = \"element\"\nload = \"shear\"\n\n" +
         text.substr(d);
  return text;
}

MemorySink runConfig(const config::RunConfig& cfg) { return taxidyn::testing::runToMemory(cfg); }

// A gear table with the reference main gear's law scaled to carry `share` of its load:
// extensive values times share, P_0, n, s_max, v_eps unchanged.
std::string gearTable(const std::string& name, double x, double share) {
  auto v = [&](double base) { return std::to_string(base * share); };
  return "[gear." + name + "]\nx = " + std::to_string(x) + "\nunsprung_weight = " + v(1000) +
         "\ntire_stiffness = " + v(15000) + "\ntire_damping = " + v(20) + "\npiston_area = " + v(24) +
         "\nair_volume = " + v(288) + "\nair_pressure = 630.0\npolytropic_exponent = 1.1\nstroke = 10.0\n"
         "orifice_compression = " + v(2) + "\norifice_extension = " + v(8) + "\nfriction = " + v(800) +
         "\nfriction_speed = 1.0\nstop_stiffness = " + v(1e6) + "\n\n";
}

// The reference beam on gears at the given positions (each with an equal share of the
// reference main gear), its cuts kept.
config::RunConfig beamOnGears(const std::vector<double>& xs, const std::vector<std::string>& sets = {}) {
  std::string text = slurp(taxidyn::testing::referenceConfigPath());
  const size_t a = text.find("[gear.nose]"), b = text.find("[runway.mat]");
  std::string gears;
  for (size_t g = 0; g < xs.size(); ++g) gears += gearTable("g" + std::to_string(g + 1), xs[g], 1.4 / xs.size());
  return config::parseConfig(text.substr(0, a) + gears + text.substr(b), "gears.toml", sets);
}

}  // namespace

TEST(Airframe, TheReferenceBeamAsAStickModelGivesTheBeamsOutput) {
  const MemorySink beam = runConfig(taxidyn::testing::referenceConfig());
  const MemorySink stick = runConfig(config::parseConfig(referenceAsStick(), "stick.toml"));
  ASSERT_EQ(beam.names(), stick.names());
  const double d = maxRelDiff(beam, stick);
  std::printf("reference as type = \"stick\": largest difference %.3e of range\n", d);
  EXPECT_LT(d, 1e-9);
}

TEST(Airframe, ThreeGearStaticsBalanceForceAndMomentAndDependOnTheModes) {
  const config::RunConfig cfg = config::loadConfig(sourceFile("configs/three-gear-beam.toml"));
  std::vector<double> nose;
  for (int p : {8, 14, 26}) {
    const run::Model m = run::buildModel(config::loadConfig(sourceFile("configs/three-gear-beam.toml"),
                                                           {"analysis.th_modes=" + std::to_string(p)}));
    double force = 0, moment = 0;
    for (size_t g = 0; g < cfg.gears.size(); ++g) {
      force += m.statics.gears[g].load;
      moment += m.statics.gears[g].load * (cfg.gears[g].x - 600.0);  // about the cg
    }
    std::printf("three gears, %d modes: loads %.6f %.6f %.6f\n", p, m.statics.gears[0].load,
                m.statics.gears[1].load, m.statics.gears[2].load);
    EXPECT_NEAR(force, 55296.0, 1e-9 * 55296.0) << p;
    EXPECT_NEAR(moment, 0.0, 1e-9 * 55296.0 * 600.0) << p;
    nose.push_back(m.statics.gears[0].load);
  }
  // Indeterminate: the loads move with the flexibility that the modes carry.
  EXPECT_GT(std::abs(nose[0] - nose[2]), 1e-6 * 55296.0);
}

TEST(Airframe, ThreeGearStaticsTendToTheRigidBodySolutionAsTheBeamStiffens) {
  // Rigid beam on three air springs: heave z and pitch θ about the cg with each gear's
  // stroke and tire deflection taking up z + θ(x_g − x_cg) (flat runway), loads in
  // force and moment balance. Solved here by nested bisection on the loads' laws.
  const std::vector<double> xs{100.0, 700.0, 900.0};
  const config::RunConfig cfg = beamOnGears(xs);
  auto loadAt = [&](int g, double za) {  // F with s(F) + (F + W_u)/k_t = −za
    const gear::GearParams& gp = cfg.gears[g];
    double lo = 0, hi = 1e6;
    for (int it = 0; it < 200; ++it) {
      const double f = 0.5 * (lo + hi);
      const gear::GearStatic s = gear::staticState(gp, f);
      (s.stroke + s.tire_deflection + za > 0 ? hi : lo) = f;
    }
    return 0.5 * (lo + hi);
  };
  auto balance = [&](double z, double th, double& f, double& m) {
    f = m = 0;
    for (int g = 0; g < 3; ++g) {
      const double fg = loadAt(g, z + th * (xs[g] - 600.0));
      f += fg;
      m += fg * (xs[g] - 600.0);
    }
  };
  // Newton on (z, θ) with a numerical Jacobian.
  double z = -8.0, th = 0.0;
  for (int it = 0; it < 30; ++it) {
    double f, m, fz, mz, ft, mt;
    balance(z, th, f, m);
    balance(z + 1e-6, th, fz, mz);
    balance(z, th + 1e-9, ft, mt);
    const double a = (fz - f) / 1e-6, b = (ft - f) / 1e-9, c = (mz - m) / 1e-6, d = (mt - m) / 1e-9;
    const double r1 = f - 55296.0, r2 = m, det = a * d - b * c;
    z -= (d * r1 - b * r2) / det;
    th -= (a * r2 - c * r1) / det;
  }
  std::vector<double> rigid;
  for (int g = 0; g < 3; ++g) rigid.push_back(loadAt(g, z + th * (xs[g] - 600.0)));
  std::vector<double> err;
  for (const char* ei : {"2.9e9", "2.9e12", "2.9e15"}) {
    const run::Model m = run::buildModel(beamOnGears(xs, {std::string("structure.ei=") + ei, "analysis.th_modes=26"}));
    double e = 0;
    for (int g = 0; g < 3; ++g) e = std::max(e, std::abs(m.statics.gears[g].load - rigid[g]));
    err.push_back(e);
    std::printf("EI = %s: largest gear-load difference from the rigid solution %.3e\n", ei, e);
  }
  // The flexible part of the compliance scales as 1/EI (once it is small against the struts').
  EXPECT_NEAR(err[1] / err[2], 1000.0, 10.0);
  EXPECT_LT(err[2], 1e-6 * 55296.0);
}

class FlatRunway : public ::testing::TestWithParam<std::vector<double>> {};

TEST_P(FlatRunway, StaysStaticWithAnyNumberOfGears) {
  config::RunConfig cfg = beamOnGears(GetParam(), {"analysis.method=time-history", "analysis.th_modes=14",
                                                   "motion.duration=2.0"});
  cfg.runway.clear();
  const run::Model model = run::buildModel(cfg);
  run::Simulation sim(model);
  MemorySink sink;
  sim.run({&sink}, nullptr);
  for (size_t c = 0; c < sim.channelNames().size(); ++c) {
    double dev = 0;
    for (const auto& r : sink.rows) dev = std::max(dev, std::abs(r[c + 1] - sim.staticValues()[c]));
    EXPECT_LT(dev, 1e-9 * std::abs(sim.staticValues()[c])) << sim.channelNames()[c];
  }
}

INSTANTIATE_TEST_SUITE_P(Gears, FlatRunway,
                         ::testing::Values(std::vector<double>{100, 700, 900}, std::vector<double>{100, 500, 800, 1000},
                                           std::vector<double>{0, 300, 700, 900, 1100}));

TEST(Airframe, ARunwayThatDoesNotStartAtZeroStartsAtRest) {
  // A tabulated profile held at 0.5 before its first point: the aircraft stands on it.
  const std::string dir = ::testing::TempDir() + "taxidyn_airframe_profile";
  std::filesystem::create_directories(dir);
  const std::string csv = dir + "/raised.csv";
  std::ofstream(csv) << "distance,elevation\n2000,0.5\n2100,0.7\n2200,0.5\n";
  config::RunConfig cfg = taxidyn::testing::referenceConfig({"motion.duration=2.0"});
  cfg.runway = {{"raised", runway::readProfileCsv(csv)}};
  const run::Model model = run::buildModel(cfg);
  EXPECT_EQ(model.statics.runway_height[0], 0.5);
  run::Simulation sim(model);
  MemorySink sink;
  sim.run({&sink}, nullptr);
  const int c = sink.column("nose.tire_force");
  ASSERT_GT(c, 0);
  double dev = 0;
  for (const auto& r : sink.rows) dev = std::max(dev, std::abs(r[c] - sim.staticValues()[c - 1]));
  EXPECT_LT(dev, 1e-9 * sim.staticValues()[c - 1]);  // was a jolt of 1149 lbf
  std::filesystem::remove_all(dir);
}

namespace {

// The half-model of the full stick demo by the spec's rule: the nodes at y >= 0, every
// centreline item halved (fuselage elements and the masses on fuselage nodes), the
// right wing and its gear as they are (the gear stands for itself and its twin).
config::RunConfig halfOf(const config::RunConfig& full) {
  config::RunConfig h = full;
  structure::StickParams& s = h.stick;
  s.symmetric = true;
  const int n = static_cast<int>(std::count_if(s.nodes.begin(), s.nodes.end(), [](auto& nd) { return nd.y >= 0; }));
  for (int i = 0; i < n; ++i) EXPECT_GE(s.nodes[i].y, 0.0);  // the left wing's nodes come last
  s.nodes.resize(n);
  std::vector<structure::StickElement> el;
  for (auto e : full.stick.elements) {
    if (e.a >= n || e.b >= n) continue;
    if (s.nodes[e.a].y == 0 && s.nodes[e.b].y == 0) {
      e.ei /= 2, e.mass_per_length /= 2, e.gj /= 2, e.polar_inertia /= 2;
    }
    el.push_back(e);
  }
  s.elements = el;
  std::vector<structure::LumpedMass> ms;
  for (auto m : full.stick.masses) {
    if (m.node >= n) continue;
    if (s.nodes[m.node].y == 0) m.mass /= 2, m.jx /= 2, m.jy /= 2;
    ms.push_back(m);
  }
  s.masses = ms;
  h.gears.clear();
  for (const auto& g : full.gears) {
    if (g.y >= 0) h.gears.push_back(g);
  }
  return h;
}

}  // namespace

TEST(Airframe, ASymmetricHalfModelGivesTheFullModelsSymmetricResponse) {
  // All modes, fixed steps (the same steps in both), symmetric input.
  const std::vector<std::string> sets{"analysis.method=time-history", "analysis.integrator=rk4",
                                      "analysis.th_modes=51", "motion.duration=3.0"};
  const config::RunConfig full = config::loadConfig(sourceFile("configs/stick-demo.toml"), sets);
  config::RunConfig half = halfOf(full);
  half.analysis.th_modes = structure::stickDofs(half.stick);
  const MemorySink a = runConfig(full), b = runConfig(half);
  // The half-model has the right wing's channels and the whole aircraft's fuselage and gears.
  for (const char* c : {"nose.strut_force", "main_right.strut_force", "wing_root_V.fs", "wing_root_M.md",
                        "wing_root_T.fs", "fuselage_V.fs", "fuselage_M.md", "pilot.acc_g"})
    EXPECT_GT(b.column(c), 0) << c;
  const double d = maxRelDiff(a, b);
  std::printf("half-model against the full model: largest difference %.3e of range\n", d);
  EXPECT_LT(d, 1e-8);
}

TEST(Airframe, ABandUnderOneWheelExcitesThatSideAndMirrorsExactly) {
  // A 1−cos bump under the left main gear only, then the same under the right only: the
  // responses are mirror images (left ↔ right) to round-off, and the far gear feels it
  // only through the structure.
  const std::string bump = "[runway.crater]\ntype = \"cosine\"\nstart = 1272.0\nlength = 200.0\nheight = 1.5\n";
  std::string text = slurp(sourceFile("configs/stick-demo.toml"));
  const size_t a = text.find("[runway.mat]"), b = text.find("[motion]");
  auto run = [&](const std::string& band) {
    return runConfig(config::parseConfig(text.substr(0, a) + bump + band + "\n" + text.substr(b),
                                         sourceFile("configs/crater.toml"), {"motion.duration=3.0"}));
  };
  const MemorySink left = run("y_max = -50.0"), right = run("y_min = 50.0");
  const int ll = left.column("main_left.strut_force"), lr = left.column("main_right.strut_force");
  double dev = 0, range = 0, far = 0;
  for (size_t i = 0; i < left.rows.size(); ++i) {
    dev = std::max(dev, std::abs(left.rows[i][ll] - right.rows[i][lr]) + std::abs(left.rows[i][lr] - right.rows[i][ll]));
    range = std::max(range, std::abs(left.rows[i][ll] - left.rows[0][ll]));
    far = std::max(far, std::abs(left.rows[i][lr] - left.rows[0][lr]));
  }
  std::printf("crater: near gear %.1f, far gear %.1f, mirror difference %.3e\n", range, far, dev);
  EXPECT_GT(range, 1000.0);
  EXPECT_LT(far, 0.5 * range);
  EXPECT_LT(dev, 1e-9 * range);
}

TEST(Airframe, AHalfModelRefusesAnAsymmetricBand) {
  std::string text = slurp(sourceFile("configs/stick-demo.toml"));
  const size_t a = text.find("[runway.mat]");
  text.insert(a, "[runway.crater]\ntype = \"cosine\"\nstart = 1272.0\nlength = 200.0\nheight = 1.5\ny_max = -50.0\n\n");
  try {
    config::parseConfig(text, "demo.toml", {"structure.symmetric=true"});
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    // Nodes at y < 0 are refused first in a half-model; either names the key.
    EXPECT_NE(std::string(e.what()).find("half-model"), std::string::npos) << e.what();
  }
}

TEST(Airframe, StickDemoRigidModesAndStaticsMatchItsMassesAndGears) {
  const run::Model m = run::buildModel(config::loadConfig(sourceFile("configs/stick-demo.toml")));
  ASSERT_EQ(m.modes.rigid, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(m.modes.kind[2], structure::ModeKind::Roll);
  // Sprung weight: fuselage 520·6 + 280·4, wings 2·(120·8 + 120·5), masses 14 900.
  const double w = 3120.0 + 1120.0 + 3120.0 + 14900.0;
  EXPECT_NEAR(m.modes.weight, w, 1e-9 * w);
  double total = 0;
  for (const auto& g : m.statics.gears) total += g.load;
  EXPECT_NEAR(total, w, 1e-9 * w);
  EXPECT_NEAR(m.statics.gears[1].load, m.statics.gears[2].load, 1e-9 * w);  // left = right
  const run::Simulation sim(m);
  // The outboard wing hangs on its root: V = its weight (3 elements, 1080, and the engine).
  EXPECT_NEAR(taxidyn::testing::staticChannel(sim, "wing_root_V.fs"), 3080.0, 1e-9 * 3080.0);
  EXPECT_NEAR(taxidyn::testing::staticChannel(sim, "wing_root_M.fs"), -206400.0, 1e-9 * 206400.0);
  EXPECT_NEAR(taxidyn::testing::staticChannel(sim, "wing_root_T.fs"), -80000.0, 1e-9 * 80000.0);  // engine 40 in forward
  EXPECT_EQ(taxidyn::testing::staticChannel(sim, "pilot.acc_g"), 0.0);
}

TEST(Airframe, TheSynthesisBackendsAndTheWindowDoNotChangeAStickModelsOutput) {
  // Roll and pitch rigid modes among the load modes, three gears, torsion channels.
  const std::string demo = sourceFile("configs/stick-demo.toml");
  const std::vector<std::string> base{"motion.duration=3.0"};
  auto with = [&](std::vector<std::string> more) {
    more.insert(more.begin(), base.begin(), base.end());
    return runConfig(config::loadConfig(demo, more));
  };
  const MemorySink rec = with({"analysis.synth=\"recurrence\""});
  const double fft = maxRelDiff(rec, with({"analysis.synth=\"fft\""}));
  const double window = maxRelDiff(rec, with({"analysis.synth=\"fft\"", "analysis.window=4096"}));
  std::printf("stick demo: fft against recurrence %.3e, fft window 4096 against recurrence %.3e of range\n", fft, window);
  EXPECT_LT(fft, 1e-12);
  EXPECT_LT(window, 1e-12);
}
