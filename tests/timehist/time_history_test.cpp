// The time history: its scheme against closed forms, its order on the full model,
// and the static state that it must hold.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "support/run_helpers.hpp"
#include "taxidyn/timehist/rk4.hpp"
#include "taxidyn/timehist/time_history.hpp"

using namespace taxidyn;

namespace {

// Step response of a damped oscillator q̈ + 2ζωq̇ + ω²q = a0, from rest.
double stepResponse(double w, double z, double a0, double t) {
  const double wd = w * std::sqrt(1 - z * z);
  return a0 / (w * w) *
         (1 - std::exp(-z * w * t) * (std::cos(wd * t) + z / std::sqrt(1 - z * z) * std::sin(wd * t)));
}

double rk4OscillatorError(double w, double z, double dt, double t_end) {
  auto f = [&](double, const Eigen::VectorXd& x, Eigen::VectorXd& xd) {
    xd(0) = x(1);
    xd(1) = 1.0 - 2 * z * w * x(1) - w * w * x(0);
  };
  timehist::Rk4Work work;
  work.resize(2);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
  const long n = std::lround(t_end / dt);
  double err = 0;
  for (long i = 0; i < n; ++i) {
    timehist::rk4Step(f, i * dt, (i + 1) * dt, x, work, timehist::FirstStage::Evaluate);
    err = std::max(err, std::abs(x(0) - stepResponse(w, z, 1.0, (i + 1) * dt)));
  }
  return err * w * w;  // relative to the static response 1/ω²
}

// Strut forces of both gears at every `every`-th sample of a time history.
std::vector<double> strutForces(const run::Model& m, int p, double dt, double t_end, int every,
                                timehist::IntegratorParams ip) {
  const structure::ModalModel modes = m.modes.truncated(p);
  const statics::StaticEquilibrium st0 = statics::solveStatics(modes, m.cfg.gears, m.statics.runway_height, m.statics.lift);
  timehist::TimeHistory th(modes, m.cfg.gears, st0, m.tracks, m.cfg.motion, dt, ip, m.cfg.lift);
  const int w = 1000;
  stream::Chunk modal(w, 3 * p, dt), gear(w, 4 * th.gears(), dt);
  timehist::TimeHistoryState st = th.initialState();
  const long n = std::lround(t_end / dt) + 1;
  std::vector<double> out;
  while (st.step < n) {
    const int rows = static_cast<int>(std::min<long>(w, n - st.step));
    th.process(st, rows, modal, gear);
    for (int i = 0; i < rows; ++i) {
      if ((modal.first_step + i) % every != 0) continue;
      for (int g = 0; g < th.gears(); ++g) out.push_back(gear.data(i, g));
    }
  }
  return out;
}

double maxDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

// Observed order from the self-differences of runs at dt, dt/2, dt/4, dt/8.
std::vector<double> observedOrders(const run::Model& m, timehist::Breakpoints mode) {
  const double t_end = 6.0;  // both gears over the whole mat
  std::vector<std::vector<double>> runs;
  for (int k = 0; k < 4; ++k) {
    const double dt = 0.001 / (1 << k);
    timehist::IntegratorParams ip;
    ip.scheme = timehist::Scheme::Rk4;
    ip.breaks = mode;
    runs.push_back(strutForces(m, 14, dt, t_end, 2 << k, ip));  // common grid of 0.002
  }
  std::vector<double> rates;
  for (int k = 0; k + 2 < 4; ++k) {
    const double e1 = maxDiff(runs[k], runs[k + 1]);
    const double e2 = maxDiff(runs[k + 1], runs[k + 2]);
    std::printf("dt %.6g -> %.6g: max strut-force change %.3e, next %.3e, order %.3f\n",
                0.001 / (1 << k), 0.001 / (2 << k), e1, e2, std::log2(e1 / e2));
    rates.push_back(std::log2(e1 / e2));
  }
  return rates;
}

}  // namespace

TEST(Rk4, LinearModeMatchesClosedFormAtFourthOrder) {
  const double w = 2 * M_PI * 5.0, z = 0.02;
  const double e1 = rk4OscillatorError(w, z, 0.004, 2.0);
  const double e2 = rk4OscillatorError(w, z, 0.002, 2.0);
  const double e3 = rk4OscillatorError(w, z, 0.001, 2.0);
  std::printf("single mode 5 Hz: errors %.3e %.3e %.3e, orders %.3f %.3f\n", e1, e2, e3,
              std::log2(e1 / e2), std::log2(e2 / e3));
  EXPECT_NEAR(std::log2(e1 / e2), 4.0, 0.2);
  EXPECT_NEAR(std::log2(e2 / e3), 4.0, 0.2);
  // The highest mode of a 14-mode model (29.3 Hz) at the default step.
  EXPECT_LT(rk4OscillatorError(2 * M_PI * 29.28, 0.02, 0.00025, 2.0), 1e-6);
}

TEST(TimeHistory, ObservedOrderOverTheMatWithKinksIsHigh) {
  const run::Model m = run::buildModel(taxidyn::testing::referenceConfig());
  const std::vector<double> rates = observedOrders(m, timehist::Breakpoints::Split);
  for (double r : rates) EXPECT_GT(r, 3.5);
}

TEST(TimeHistory, SteppingOverKinksLosesTheOrder) {
  // Without landing on the kinks the tire-damping jump costs the scheme its order
  // (first order at best; irregular, as the kink falls anywhere in a step).
  const run::Model m = run::buildModel(taxidyn::testing::referenceConfig());
  const std::vector<double> rates = observedOrders(m, timehist::Breakpoints::Ignore);
  for (double r : rates) EXPECT_LT(r, 1.5);
}

TEST(TimeHistory, StaticStateIsAnEquilibriumOfTheTotalEquations) {
  const run::Model m = run::buildModel(taxidyn::testing::referenceConfig());
  const structure::StickModel beam(m.cfg.stick);
  const structure::ModeShapes shapes = structure::solveModes(beam);
  Eigen::VectorXd p = beam.gravityLoad();
  double weight = 0;
  for (size_t g = 0; g < m.cfg.gears.size(); ++g) {
    const auto& gp = m.cfg.gears[g];
    const auto& gs = m.statics.gears[g];
    p(beam.dof(gp.node, structure::Dof::W)) += gear::strutForce(gp, gs.stroke, 0.0).total();
    weight += gs.load;
    // Unsprung mass: tire force = strut force + own weight.
    EXPECT_NEAR(gear::tireForce(gp, gs.tire_deflection, 0.0), gs.load + gp.unsprung_weight,
                1e-12 * gs.load);
  }
  EXPECT_NEAR(weight, 55296.0, 1e-9);
  // Every modal equation in totals: ω²M_j q_j = φ_jᵀ P.
  ASSERT_EQ(m.statics.q.size(), 8);  // in the time history's modes
  for (int j = 0; j < m.statics.q.size(); ++j) {
    const double f = shapes.phi.col(j).dot(p);
    const double lhs = m.modes.omega(j) * m.modes.omega(j) * m.modes.gen_mass(j) * m.statics.q(j);
    EXPECT_NEAR(lhs, f, 1e-9 * 55296.0 * std::max(1.0, shapes.phi.col(j).cwiseAbs().maxCoeff()))
        << "mode " << j + 1;
  }
}

TEST(TimeHistory, FlatRunwayStaysStatic) {
  config::RunConfig cfg = taxidyn::testing::referenceConfig({"analysis.method=time-history", "analysis.th_modes=14"});
  cfg.runway.clear();
  const run::Model model = run::buildModel(cfg);
  run::Simulation sim(model);
  taxidyn::testing::MemorySink sink;
  sim.run({&sink}, nullptr);
  const double fs_static = sim.staticValues()[0];
  ASSERT_GT(fs_static, 1000.0);
  ASSERT_EQ(sink.rows.size(), 5001u);
  for (size_t c = 0; c < sim.channelNames().size(); ++c) {
    double dev = 0;
    for (const auto& r : sink.rows) dev = std::max(dev, std::abs(r[c + 1] - sim.staticValues()[c]));
    EXPECT_LT(dev, 1e-9 * fs_static) << sim.channelNames()[c];
  }
}

TEST(TimeHistory, Dopri5MatchesTheRk4ReferenceToItsTolerance) {
  // Reference: RK4 (order 4, kinks split) at dt/4; the adaptive scheme's dense output
  // on the same samples at dt, as its tolerance tightens.
  const run::Model m = run::buildModel(taxidyn::testing::referenceConfig());
  timehist::IntegratorParams rk4;
  rk4.scheme = timehist::Scheme::Rk4;
  const std::vector<double> ref = strutForces(m, 14, 0.0000625, 6.0, 32, rk4);
  std::vector<double> err;
  for (double tol : {1e-6, 1e-8, 1e-10}) {
    timehist::IntegratorParams ip;
    ip.scheme = timehist::Scheme::Dopri5;
    ip.tolerance = tol;
    err.push_back(maxDiff(strutForces(m, 14, 0.00025, 6.0, 8, ip), ref));
    std::printf("dopri5 tolerance %.0e: max strut-force error %.3e (range ~1e4)\n", tol, err.back());
  }
  EXPECT_LT(err[1], 1e-3);          // default tolerance: 1e-7 of the strut-force range
  EXPECT_LT(err[2], 1e-4);
  EXPECT_GT(err[0] / err[2], 100);  // the error follows the tolerance
}

// The motion's closed forms: X(t(x)) = x, V = dX/dt, and a rollout that stops holds.
TEST(Motion, DistanceSpeedAndTimeAreOneSchedule) {
  timehist::MotionParams p;
  p.speed = 200.0;
  for (double a : {0.0, 150.0, -40.0}) {
    p.acceleration = a;
    const timehist::Motion m(p);
    for (double x : {0.0, 10.0, 300.0, 499.0}) {
      const double t = m.timeAt(x);
      EXPECT_NEAR(m.distance(t), x, 1e-12 * std::max(1.0, x)) << "a = " << a;
      const double h = 1e-5;
      EXPECT_NEAR((m.distance(t + h) - m.distance(t - h)) / (2 * h), m.speed(t), 1e-6 * p.speed) << "a = " << a;
    }
  }
  // −40 from 200: stops at t = 5 after 500, then holds; 501 is never reached.
  p.acceleration = -40.0;
  const timehist::Motion m(p);
  EXPECT_DOUBLE_EQ(m.speed(5.0), 0.0);
  EXPECT_DOUBLE_EQ(m.speed(7.0), 0.0);
  EXPECT_DOUBLE_EQ(m.distance(7.0), 500.0);
  EXPECT_DOUBLE_EQ(m.timeAt(500.0), 5.0);
  EXPECT_TRUE(std::isinf(m.timeAt(501.0)));
}

// A takeoff roll over the mat: the scheme keeps its order when the kinks are crossed on
// the quadratic X(t) (the step split at the closed-form times).
TEST(TimeHistory, ObservedOrderWithAnAccelerationIsHigh) {
  const run::Model m = run::buildModel(taxidyn::testing::referenceConfig({"motion.speed=300.0", "motion.acceleration=150.0"}));
  const std::vector<double> rates = observedOrders(m, timehist::Breakpoints::Split);
  for (double r : rates) EXPECT_GT(r, 3.5);
}

// A schedule whose knots fall between samples, with the lift of a table against V
// (a kink in L(t) wherever V passes one of its speeds), over the mat: the scheme keeps
// its order (the steps end on those times as on the profile's kinks; a kink in the
// right-hand side's slope alone costs RK4 less than its global error here).
TEST(TimeHistory, ObservedOrderWithAScheduleAndALiftTableIsHigh) {
  config::RunConfig cfg = taxidyn::testing::referenceConfig();
  cfg.motion.schedule_time = {0.0, 1.3001, 3.7003, 6.5};
  cfg.motion.schedule_speed = {300.0, 700.0, 420.0, 520.0};
  cfg.motion.speed = 300.0;
  cfg.lift.speeds = {0.0, 450.0, 650.0};
  cfg.lift.forces = {0.0, 0.0, 6000.0};
  cfg.lift.nodes = {5, 6};
  cfg.lift.fractions = {0.5, 0.5};
  const run::Model m = run::buildModel(cfg);
  const std::vector<double> rates = observedOrders(m, timehist::Breakpoints::Split);
  for (double r : rates) EXPECT_GT(r, 3.5);
}

// The kink times of a schedule: its knots, and where V passes a given speed on each
// piece, t_i + (v − V_i)/a_i, ascending; a held piece passes none.
TEST(Motion, KinkTimesAreTheKnotsAndTheSpeedCrossings) {
  timehist::MotionParams p;
  p.schedule_time = {0.0, 2.0, 5.0, 8.0};
  p.schedule_speed = {100.0, 300.0, 300.0, 0.0};
  const timehist::Motion m(p);
  const std::vector<double> t = m.kinkTimes(100.0, {200.0, 300.0, 50.0});
  // 200 at t = 1 (rising) and 6 (falling, 300 − 100·(t − 5)); 50 at 7.5; 300 is reached
  // at the knot 2 and left at the knot 5.
  const std::vector<double> expected{1.0, 2.0, 5.0, 6.0, 7.5, 8.0};
  ASSERT_EQ(t.size(), expected.size());
  for (size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i], expected[i], 1e-14 * 8) << i;
  EXPECT_TRUE(timehist::Motion(timehist::MotionParams{}).kinkTimes(100.0, {1.0}).empty());
  EXPECT_EQ(m.kinkTimes(5.5).size(), 2u);  // the knots before 5.5
}

// A step on the runway, reached under acceleration: the nose wheel's tire force stays
// at its static value until the closed-form time t* = 2x/(V0 + sqrt(V0² + 2ax)) and
// has jumped at the first sample after it.
TEST(TimeHistory, AStepIsReachedAtTheClosedFormTimeOfTheSchedule) {
  config::RunConfig cfg = taxidyn::testing::referenceConfig({"motion.speed=100.0", "motion.acceleration=250.0"});
  runway::RampParams step;
  step.start = 400.0;
  step.height = 0.5;
  cfg.runway = {runway::NamedFeature{"step", step}};
  const run::Model m = run::buildModel(cfg);
  const double v0 = 100.0, a = 250.0, x = 400.0;  // the nose gear starts at 0
  const double t_star = 2 * x / (v0 + std::sqrt(v0 * v0 + 2 * a * x));
  const double dt = 0.001;
  timehist::IntegratorParams ip;
  ip.scheme = timehist::Scheme::Rk4;
  const std::vector<double> f = strutForces(m, 8, dt, 2.0, 1, ip);  // strut forces (nose, main) per sample
  // The tire pushes the strut only through the unsprung mass: watch the nose's strut
  // force for the first change.
  long first = -1;
  for (size_t i = 0; i < f.size() / 2; ++i) {
    if (std::abs(f[2 * i] - f[0]) > 1e-9 * std::abs(f[0])) {
      first = static_cast<long>(i);
      break;
    }
  }
  ASSERT_GT(first, 0);
  EXPECT_GT(first * dt, t_star);
  EXPECT_LE(first * dt, t_star + dt + 1e-12);
  std::printf("step at x = 400 reached at t* = %.6f; first change at t = %.6f\n", t_star, first * dt);
}

// A speed schedule: linear pieces, X at the knots the trapezoid sums, t(X) its inverse,
// the last speed held.
TEST(Motion, AScheduleIsPiecewiseLinearInSpeed) {
  timehist::MotionParams p;
  p.schedule_time = {0.0, 2.0, 5.0, 8.0};
  p.schedule_speed = {100.0, 300.0, 300.0, 0.0};
  const timehist::Motion m(p);
  const double knots[] = {0.0, 400.0, 400.0 + 900.0, 400.0 + 900.0 + 450.0};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(m.distance(p.schedule_time[i]), knots[i], 1e-12 * knots[3]);
    EXPECT_NEAR(m.speed(p.schedule_time[i]), p.schedule_speed[i], 1e-12 * 300);
  }
  for (double x : {50.0, 400.0, 1000.0, 1700.0}) EXPECT_NEAR(m.distance(m.timeAt(x)), x, 1e-9 * x);
  EXPECT_DOUBLE_EQ(m.distance(20.0), 1750.0);  // at rest after t = 8
  EXPECT_TRUE(std::isinf(m.timeAt(1751.0)));
  EXPECT_DOUBLE_EQ(m.timeAt(1750.0), 8.0);
}

// The same takeoff roll as an acceleration and as a two-knot schedule: the runs agree
// to round-off (their pieces' accelerations differ in the last bit).
TEST(TimeHistory, AScheduleOfOnePieceIsTheAcceleration) {
  const auto a = taxidyn::testing::runToMemory(
      taxidyn::testing::referenceConfig({"motion.speed=300.0", "motion.acceleration=150.0", "motion.duration=4.0"}));
  config::RunConfig cfg = taxidyn::testing::referenceConfig({"motion.duration=4.0"});
  cfg.motion.acceleration = 0;
  cfg.motion.schedule_time = {0.0, 4.0};
  cfg.motion.schedule_speed = {300.0, 300.0 + 150.0 * 4.0};
  const auto b = taxidyn::testing::runToMemory(cfg);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (size_t c = 1; c < a.rows[0].size(); ++c) {
    double lo = INFINITY, hi = -INFINITY, d = 0;
    for (size_t i = 0; i < a.rows.size(); ++i) {
      lo = std::min(lo, a.rows[i][c]);
      hi = std::max(hi, a.rows[i][c]);
      d = std::max(d, std::abs(a.rows[i][c] - b.rows[i][c]));
    }
    EXPECT_LE(d, 1e-9 * (hi - lo) + 1e-12) << a.names()[c - 1];
  }
}

// Replaying a recorded step sequence (recordSteps, replaySteps): the iterative hybrid's
// passes after the first and the decoupling estimate's shadow take steps so.
namespace {

// A smooth attachment motion from rest at t_on: the same displacement at both gears,
// amp·(1 − cos ω(t − t_on)), amplitude `amp` [length], angular frequency w [1/time].
class SineInput : public timehist::AttachmentInput {
 public:
  SineInput(double amp, double w, double t_on = 0.0) : amp_(amp), w_(w), t_on_(t_on) {}
  void from(double) override {}
  void at(double t, double* w, double* wd) override {
    const double u = std::max(t - t_on_, 0.0);
    for (int g = 0; g < 2; ++g) {
      w[g] = amp_ * (1.0 - std::cos(w_ * u));
      wd[g] = amp_ * w_ * std::sin(w_ * u);
    }
  }

 private:
  double amp_, w_, t_on_;
};

// The reference's 8-mode time history, windows of 128 samples.
struct Th {
  run::Model m = run::buildModel(taxidyn::testing::referenceConfig());
  structure::ModalModel modes = m.modes.truncated(8);
  statics::StaticEquilibrium st0 =
      statics::solveStatics(modes, m.cfg.gears, m.statics.runway_height, m.statics.lift);
  double dt = m.cfg.analysis.dt;
  timehist::TimeHistory make() const {
    timehist::IntegratorParams ip;
    ip.tolerance = timehist::kHybridTolerance;
    return timehist::TimeHistory(modes, m.cfg.gears, st0, m.tracks, m.cfg.motion, dt, ip, m.cfg.lift);
  }
  stream::Chunk modal{128, 3 * 8, dt}, gear{128, 8, dt};
};

bool sameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

bool sameState(const timehist::TimeHistoryState& a, const timehist::TimeHistoryState& b) {
  return a.step == b.step && a.t0 == b.t0 && a.h == b.h && a.h_next == b.h_next && a.fsal == b.fsal &&
         sameBits(a.x, b.x) && sameBits(a.x0, b.x0) && sameBits(a.k, b.k);
}

}  // namespace

TEST(TimeHistory, ReplayingItsOwnStepsWithTheSameInputRepeatsAPassBitForBit) {
  // Every window over the mat (0 … 6 s) twice from the same state: recorded, then
  // replayed; without an input (steps straddle the windows' ends) and with one (they end
  // there). The replay has no error estimate: the same steps give the same bits.
  Th f;
  for (const bool with_input : {false, true}) {
    timehist::TimeHistory th = f.make();
    SineInput input(0.05, 60.0);  // 0.05 in at 9.5 Hz, about the higher modes' size
    if (with_input) th.setAttachmentInput(&input);
    timehist::StepRecord rec;
    timehist::TimeHistoryState st = th.initialState();
    stream::Chunk modal2 = f.modal, gear2 = f.gear;
    long windows = 0, steps = 0;
    while (st.step < 24001) {
      const timehist::TimeHistoryState start = st;
      th.recordSteps(&rec);
      th.replaySteps(nullptr);
      th.process(st, 128, f.modal, f.gear);
      const long accepted = th.acceptedSteps(), rejected = th.rejectedSteps();
      timehist::TimeHistoryState again = start;
      th.recordSteps(nullptr);
      th.replaySteps(&rec);
      th.process(again, 128, modal2, gear2);
      ASSERT_TRUE(sameState(st, again)) << "input " << with_input << ", window at step " << start.step;
      ASSERT_TRUE(sameBits(f.modal.data, modal2.data) && sameBits(f.gear.data, gear2.data)) << start.step;
      EXPECT_EQ(th.rejectedSteps(), rejected) << "a replay rejects nothing";
      steps += th.acceptedSteps() - accepted;
      ++windows;
      th.clearEvents();
    }
    EXPECT_EQ(th.replayFallbacks(), 0);
    std::printf("input %d: %ld windows replayed bit for bit, %.2f steps per window\n", with_input, windows,
                static_cast<double>(steps) / windows);
    EXPECT_GT(steps, windows) << "the mat takes several steps per window";
  }
}

TEST(TimeHistory, AReplayWithAnotherInputDiffersByTheInputOnly) {
  // The shadow of the decoupling estimate: a plain time history's steps, replayed with
  // an attachment input (cut at each window's end), against the same input with steps
  // of its own. The strut forces that the input changes by dF agree to a small part of
  // dF: the replayed steps are as good for the moved attachments. As the higher modes
  // do, the input moves once the struts do (the nose on the mat from t = 2.41 s): the
  // plain pass's steps before, up to 0.05 s on the flat runway, resolve no input.
  Th f;
  timehist::TimeHistory plain = f.make(), adaptive = f.make(), replayed = f.make();
  SineInput input(0.05, 30.0, 2.5);
  adaptive.setAttachmentInput(&input);
  replayed.setAttachmentInput(&input);
  timehist::StepRecord rec;
  plain.recordSteps(&rec);
  replayed.replaySteps(&rec);
  timehist::TimeHistoryState sp = plain.initialState(), sa = adaptive.initialState(), sr = replayed.initialState();
  stream::Chunk ga = f.gear, gr = f.gear, modal = f.modal;
  double change = 0, diff = 0;  // largest |F_a − F_plain| and |F_r − F_a| [force]
  while (sp.step < 24001) {
    plain.process(sp, 128, modal, f.gear);
    adaptive.process(sa, 128, modal, ga);
    replayed.process(sr, 128, modal, gr);
    for (int i = 0; i < 128; ++i) {
      for (int g = 0; g < 2; ++g) {
        change = std::max(change, std::abs(ga.data(i, g) - f.gear.data(i, g)));
        diff = std::max(diff, std::abs(gr.data(i, g) - ga.data(i, g)));
      }
    }
    for (timehist::TimeHistory* th : {&plain, &adaptive, &replayed}) th->clearEvents();
  }
  std::printf("strut-force change by the input %.6g lbf; replayed vs adaptive steps %.3e lbf (%.3e of it); "
              "steps: plain %ld, adaptive %ld + %ld rejected, replayed %ld + %ld\n",
              change, diff, diff / change, plain.acceptedSteps(), adaptive.acceptedSteps(), adaptive.rejectedSteps(),
              replayed.acceptedSteps(), replayed.rejectedSteps());
  EXPECT_EQ(replayed.replayFallbacks(), 0);
  EXPECT_EQ(replayed.rejectedSteps(), 0);
  EXPECT_GT(change, 10.0) << "the input moves the strut forces";
  EXPECT_LT(diff, 2e-4 * change) << "measured 8.6e-5";
}

TEST(TimeHistory, AReplayedStepThatFaultsFallsBackToTheErrorControl) {
  // From t = 2.56 s (the nose gear on the mat), a record of steps of 0.05 s (cut at the
  // runway's breakpoints), replayed with a violent input (0.5 in at 16 Hz: the struts
  // move at 50 in/s): a stage leaves the model's range, and the window goes on
  // adaptively from that step's start, to the adaptive pass's answer within the
  // integrator's tolerance.
  Th f;
  timehist::TimeHistory th = f.make(), ref = f.make();
  timehist::TimeHistoryState st = th.initialState(), sr = ref.initialState();
  SineInput input(0.5, 100.0, 2.56);
  th.setAttachmentInput(&input);
  ref.setAttachmentInput(&input);
  while (st.step < 10240) {
    th.process(st, 128, f.modal, f.gear);
    ref.process(sr, 128, f.modal, f.gear);
  }
  ASSERT_TRUE(sameState(st, sr));
  timehist::StepRecord rec;
  for (int k = 0; k < 4; ++k) rec.steps.push_back({st.t0 + st.h + 0.05 * k, 0.05, 0.05});
  th.replaySteps(&rec);
  stream::Chunk gr = f.gear;
  th.process(st, 128, f.modal, gr);
  ref.process(sr, 128, f.modal, f.gear);
  double diff = 0, change = 0;
  for (int i = 0; i < 128; ++i) {
    for (int g = 0; g < 2; ++g) {
      diff = std::max(diff, std::abs(gr.data(i, g) - f.gear.data(i, g)));
      change = std::max(change, std::abs(f.gear.data(i, g) - f.gear.data(0, g)));
    }
  }
  std::printf("after the fallback: %.3e lbf from the adaptive pass (the window's strut forces vary by %.6g lbf)\n",
              diff, change);
  EXPECT_EQ(th.replayFallbacks(), 1);
  EXPECT_LT(diff, 1e-5 * change);
}
