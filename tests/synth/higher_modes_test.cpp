// The iterative hybrid's higher modes at the gear attachments (synth::HigherModes):
// on the samples, the recurrence; inside a sample interval, a fine RK4 integration of
// the modes under the held forces; any order of requests after from() the same bits;
// two windows the same as one.
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <random>
#include <vector>

#include "taxidyn/synth/higher_modes.hpp"
#include "taxidyn/synth/mode_recurrence.hpp"

using namespace taxidyn;

namespace {

constexpr double kDt = 2.5e-4;

// Three modes (ω·dt 0.05, 1.5, 6: series, series, trigonometric), two gears, two inputs.
struct Modes3 {
  Eigen::VectorXd omega{{0.05 / kDt, 1.5 / kDt, 6.0 / kDt}}, zeta{{0.02, 0.05, 0.02}}, mass{{2.0, 0.7, 5.0}};
  Eigen::MatrixXd part{{1.0, -0.3}, {0.4, 0.9}, {-0.8, 0.2}};   // modes × inputs
  Eigen::MatrixXd rows{{0.5, -1.2, 0.3}, {1.0, 0.7, -0.4}};     // gears × modes
};

// Inputs of `n` samples from `first` on, smooth with some roughness (forces ~ 1e3).
stream::Chunk inputs(long first, int n) {
  stream::Chunk u(n, 2, kDt);
  u.first_step = first;
  u.rows = n;
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(first + i) * kDt;
    u.data(i, 0) = 1e3 * std::sin(40.0 * t) + 50.0 * std::cos(900.0 * t);
    u.data(i, 1) = -7e2 * std::cos(25.0 * t) + 30.0 * std::sin(1300.0 * t);
  }
  return u;
}

// Two evaluations of the attachments' motion at t, a's against b's: the largest difference
// so far into `worst` and the largest value into `scale` (rates times dt, displacements).
void accumulateDifference(synth::HigherModes& a, synth::HigherModes& b, double t, double& worst, double& scale) {
  double w[2], wd[2], v[2], vd[2];
  a.at(t, w, wd);
  b.at(t, v, vd);
  for (int g = 0; g < 2; ++g) {
    scale = std::max({scale, std::abs(v[g]), std::abs(vd[g]) * kDt});
    worst = std::max({worst, std::abs(w[g] - v[g]), std::abs(wd[g] - vd[g]) * kDt});
  }
}

// The attachments' motion at t by RK4 with 2000 substeps per interval from sample −1 at rest,
// the modal forces held linearly between the samples of u (sample k at row k − first).
void reference(const Modes3& s, const stream::Chunk& u, double t, double* w, double* wd) {
  const int m = static_cast<int>(s.omega.size());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m), v = Eigen::VectorXd::Zero(m);
  auto input = [&](long k, int i) {
    const long r = k - u.first_step;
    if (r < 0) return 0.0;  // at rest before the window (first = 0)
    return u.data(std::min<long>(r, u.rows - 1), i);  // past the last sample: weight 0 at it
  };
  auto force = [&](double tt, Eigen::VectorXd& f) {
    const long k = static_cast<long>(std::floor(tt / kDt + 1e-9));
    const double a = (tt - static_cast<double>(k) * kDt) / kDt;
    for (int j = 0; j < m; ++j) {
      double f0 = 0, f1 = 0;
      for (int i = 0; i < 2; ++i) f0 += s.part(j, i) * input(k, i), f1 += s.part(j, i) * input(k + 1, i);
      f(j) = (1 - a) * f0 + a * f1;
    }
  };
  const int sub = 2000;
  double tt = -kDt;
  const int steps = static_cast<int>(std::llround((t + kDt) / kDt * sub));
  const double h = (t + kDt) / steps;
  Eigen::VectorXd f(m);
  auto acc = [&](double time, const Eigen::VectorXd& qq, const Eigen::VectorXd& vv, Eigen::VectorXd& out) {
    force(time, f);
    for (int j = 0; j < m; ++j)
      out(j) = f(j) / s.mass(j) - 2 * s.zeta(j) * s.omega(j) * vv(j) - s.omega(j) * s.omega(j) * qq(j);
  };
  Eigen::VectorXd a1(m), a2(m), a3(m), a4(m);
  for (int n = 0; n < steps; ++n, tt += h) {
    acc(tt, q, v, a1);
    const Eigen::VectorXd q2 = q + 0.5 * h * v, v2 = v + 0.5 * h * a1;
    acc(tt + 0.5 * h, q2, v2, a2);
    const Eigen::VectorXd q3 = q + 0.5 * h * v2, v3 = v + 0.5 * h * a2;
    acc(tt + 0.5 * h, q3, v3, a3);
    const Eigen::VectorXd q4 = q + h * v3, v4 = v + h * a3;
    acc(tt + h, q4, v4, a4);
    q += h / 6 * (v + 2 * v2 + 2 * v3 + v4);
    v += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
  }
  for (int g = 0; g < 2; ++g) {
    w[g] = s.rows.row(g).dot(q);
    wd[g] = s.rows.row(g).dot(v);
  }
}

// hm (set on the window u from rest) against reference() at the times: the largest
// differences of w and ẇ and their largest values; with `other` (set alike), also the
// largest difference of hm from it, of either, relative to the reference's value.
struct Apart {
  double worst = 0, scale = 0, worst_v = 0, scale_v = 0, other = 0;
};
Apart againstReference(const Modes3& s, const stream::Chunk& u, synth::HigherModes& hm,
                       std::initializer_list<double> times, synth::HigherModes* other = nullptr) {
  Apart a;
  for (double t : times) {
    hm.from(t);
    double w[2], wd[2], r[2], rd[2], x[2], xd[2];
    hm.at(t, w, wd);
    if (other) other->at(t, x, xd);
    reference(s, u, t, r, rd);
    for (int g = 0; g < 2; ++g) {
      a.worst = std::max(a.worst, std::abs(w[g] - r[g]));
      a.scale = std::max(a.scale, std::abs(r[g]));
      a.worst_v = std::max(a.worst_v, std::abs(wd[g] - rd[g]));
      a.scale_v = std::max(a.scale_v, std::abs(rd[g]));
      if (other)
        a.other = std::max({a.other, std::abs(w[g] - x[g]) / std::abs(r[g]), std::abs(wd[g] - xd[g]) / std::abs(rd[g])});
    }
  }
  return a;
}

// Two copies of hm set on u: one asked at each time as they come (back and forth),
// the other at each after a detour to a later interval; the same bits.
void expectAnyOrderTheSameBits(const synth::HigherModes& hm, const stream::Chunk& u) {
  synth::HigherModes a = hm, b = hm;
  a.setWindow(a.initialState(), u);
  b.setWindow(b.initialState(), u);
  a.from(10 * kDt);
  b.from(10 * kDt);
  for (double t : {12.3 * kDt, 10.5 * kDt, 20.0 * kDt, 11.1 * kDt, 25.7 * kDt}) {
    double w[2], wd[2], x[2], xd[2];
    a.at(t, w, wd);
    b.at(29.9 * kDt, x, xd);
    b.at(t, x, xd);
    for (int g = 0; g < 2; ++g) {
      EXPECT_EQ(w[g], x[g]) << t;
      EXPECT_EQ(wd[g], xd[g]) << t;
    }
  }
}

}  // namespace

TEST(HigherModes, OnAndBetweenTheSamplesItIsTheModesResponseToTheHeldForces) {
  const Modes3 s;
  synth::HigherModes hm(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 64);
  const stream::Chunk u = inputs(0, 40);
  hm.setWindow(hm.initialState(), u);
  const Apart ap = againstReference(s, u, hm, {0.0, 3 * kDt, 3.3 * kDt, 10.71 * kDt, 25.5 * kDt, 38.9 * kDt, 39 * kDt});
  const double worst = ap.worst, scale = ap.scale, worst_v = ap.worst_v, scale_v = ap.scale_v;
  std::printf("against RK4 at dt/2000: displacement %.3e, velocity %.3e of their largest\n", worst / scale,
              worst_v / scale_v);
  EXPECT_GT(scale, 0.0);
  EXPECT_LT(worst, 1e-11 * scale);
  EXPECT_LT(worst_v, 1e-11 * scale_v);
}

TEST(HigherModes, RequestsInAnyOrderAfterFromGiveTheSameBits) {
  const Modes3 s;
  synth::HigherModes a(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 64), b = a;
  const stream::Chunk u = inputs(0, 50);
  a.setWindow(a.initialState(), u);
  b.setWindow(b.initialState(), u);
  std::vector<double> times;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> in(10 * kDt, 30 * kDt);
  for (int i = 0; i < 40; ++i) times.push_back(in(rng));
  a.from(10 * kDt);
  b.from(10 * kDt);
  std::vector<double> wa, wb;
  for (double t : times) {  // a: as they come (back and forth); b: each alone after a detour
    double w[2], wd[2];
    a.at(t, w, wd);
    wa.insert(wa.end(), {w[0], w[1], wd[0], wd[1]});
    b.at(29.9 * kDt, w, wd);
    b.at(t, w, wd);
    wb.insert(wb.end(), {w[0], w[1], wd[0], wd[1]});
  }
  EXPECT_EQ(wa, wb);
}

TEST(HigherModes, TwoWindowsCarryTheStateOfOne) {
  const Modes3 s;
  synth::HigherModes hm(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 64);
  // One window of 48 samples, committed: the state at sample 47 and its inputs.
  synth::HigherModesState one = hm.initialState();
  hm.setWindow(one, inputs(0, 48));
  hm.commit(one);
  // Two of 24.
  synth::HigherModesState two = hm.initialState();
  hm.setWindow(two, inputs(0, 24));
  hm.commit(two);
  hm.setWindow(two, inputs(24, 24));
  hm.commit(two);
  EXPECT_EQ(one.step, 48);
  EXPECT_EQ(two.step, 48);
  EXPECT_EQ(one.u, two.u);
  EXPECT_LT((one.x - two.x).cwiseAbs().maxCoeff(), 1e-15 * one.x.cwiseAbs().maxCoeff());
  // And the motion inside the next window from either is the same.
  double w1[2], w2[2], v1[2], v2[2];
  hm.setWindow(one, inputs(48, 8));
  hm.from(50.5 * kDt);
  hm.at(50.5 * kDt, w1, v1);
  hm.setWindow(two, inputs(48, 8));
  hm.from(50.5 * kDt);
  hm.at(50.5 * kDt, w2, v2);
  for (int g = 0; g < 2; ++g) EXPECT_NEAR(w1[g], w2[g], 1e-14 * std::abs(w1[g]));
}

TEST(HigherModes, TheHermiteInterpolantIsTheExactResponseOnTheSamplesAndNearItBetween) {
  // BetweenSamples::Hermite (the plain hybrid's decoupling estimate): on the samples the
  // exact states (to round-off of the sum); between them the cubic through the exact w,
  // ẇ at both ends, whose error is O(dt⁴·w'''') of the response: here 1e-3 of the
  // largest displacement and 1e-2 of the largest rate at most (the ω·dt = 6 mode swings
  // within an interval, but its share is 1/(ω·dt)² of its force's), measured below.
  const Modes3 s;
  synth::HigherModes exact(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 64);
  synth::HigherModes herm(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 64, synth::BetweenSamples::Hermite);
  const stream::Chunk u = inputs(0, 40);
  exact.setWindow(exact.initialState(), u);
  herm.setWindow(herm.initialState(), u);
  double on = 0, between = 0, between_v = 0, scale = 0, scale_v = 0;
  for (int i = 0; i < 39 * 8; ++i) {
    const double t = i * kDt / 8;
    exact.from(t);
    herm.from(t);
    double w[2], wd[2], h[2], hd[2];
    exact.at(t, w, wd);
    herm.at(t, h, hd);
    for (int g = 0; g < 2; ++g) {
      scale = std::max(scale, std::abs(w[g]));
      scale_v = std::max(scale_v, std::abs(wd[g]));
      if (i % 8 == 0) {
        on = std::max({on, std::abs(h[g] - w[g]), std::abs(hd[g] - wd[g])});
      } else {
        between = std::max(between, std::abs(h[g] - w[g]));
        between_v = std::max(between_v, std::abs(hd[g] - wd[g]));
      }
    }
  }
  std::printf("Hermite against exact: on the samples %.1e, between %.2e (displacement) and %.2e (rate) of "
              "their largest\n", on / std::min(scale, scale_v), between / scale, between_v / scale_v);
  EXPECT_LT(on, 1e-13 * std::min(scale, scale_v));
  EXPECT_LT(between, 1e-3 * scale);
  EXPECT_LT(between_v, 1e-2 * scale_v);
  // Requests in any order after from(): the same bits (the cached ends do not leak).
  expectAnyOrderTheSameBits(herm, u);
}

TEST(HigherModes, BuiltExactItsHermiteSamplesAreTheInputsConvolutionsAsTheRecurrencesAre) {
  // One built Exact for short windows (≤ 64 samples), switched to Hermite, takes the
  // samples of its cubic as the window's free response (kept while the window starts
  // from the same state) plus the inputs' convolution with the unit input's response;
  // one built Hermite steps the recurrence. The same samples to round-off: on a window
  // from rest, then on two passes of a window from a moving state with different inputs
  // (the free response kept), then on one from another state (made anew).
  const Modes3 s;
  synth::HigherModes conv(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 48);
  synth::HigherModes rec(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 48, synth::BetweenSamples::Hermite);
  synth::HigherModes exact(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 48);
  conv.setBetween(synth::BetweenSamples::Hermite);
  double worst = 0.0;
  auto compare = [&](const synth::HigherModesState& st, const stream::Chunk& u) {
    conv.setWindow(st, u);
    rec.setWindow(st, u);
    double scale = 0.0, diff = 0.0;
    for (int i = 0; i < (u.rows + 1) * 4; ++i) {
      accumulateDifference(conv, rec, static_cast<double>(u.first_step) * kDt + i * kDt / 4, diff, scale);
    }
    ASSERT_GT(scale, 0.0);
    worst = std::max(worst, diff / scale);
  };
  compare(conv.initialState(), inputs(0, 48));
  // A moving state: the exact one after a window.
  synth::HigherModesState st = exact.initialState();
  exact.setWindow(st, inputs(0, 48));
  exact.commit(st);
  stream::Chunk u = inputs(48, 40);
  compare(st, u);
  for (int i = 0; i < u.rows; ++i) u.data(i, 0) *= 1.3, u.data(i, 1) -= 200.0;  // the next pass's inputs
  compare(st, u);
  exact.setWindow(st, u);
  exact.commit(st);
  compare(st, inputs(88, 48));
  std::printf("convolved against stepped Hermite samples: %.2e of the largest\n", worst);
  EXPECT_LT(worst, 1e-12);
}

namespace {

// Modes3 and three stiff modes (ω·dt = 40, 160, 640 times `stiff`), masses 1 … 3: the
// stiff ones far above the inputs' frequencies (≤ 1300 rad/s against ≥ 1.6e5).
struct Modes6 {
  Eigen::VectorXd omega, zeta, mass;
  Eigen::MatrixXd part, rows;
  explicit Modes6(double stiff) {
    const Modes3 s;
    omega.resize(6);
    omega << s.omega, Eigen::Vector3d(40.0, 160.0, 640.0) * (stiff / kDt);
    zeta.resize(6);
    zeta << s.zeta, 0.02, 0.05, 0.02;
    mass.resize(6);
    mass << s.mass, 1.0, 2.0, 3.0;
    part.resize(6, 2);
    part << s.part, Eigen::MatrixXd{{0.7, -0.5}, {1.1, 0.3}, {-0.6, 0.9}};
    rows.resize(2, 6);
    rows << s.rows, Eigen::MatrixXd{{0.9, -0.4, 0.6}, {0.5, 1.2, -0.8}};
  }
};

}  // namespace

TEST(HigherModes, ModesFarAboveTheForcingEnterByTheirStaticFlexibility) {
  // Above quasi_static_above a mode's displacement is its static one, rows·f/(ω²M), of
  // the held forces: what that leaves out is its dynamic amplification, O((ω_f/ω)²), the
  // lag of its damping, O(ζ·ω_f/ω), and the transient each kink of the hold starts,
  // O(ω_f²·dt/ω): at most first order in 1/ω, so four times the frequencies give at
  // least twice less error. The exact modes are as exact as without the others.
  const stream::Chunk u = inputs(0, 60);
  std::vector<double> err;
  for (double stiff : {1.0, 4.0}) {
    const Modes6 s(stiff);
    synth::HigherModes all(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 64);
    synth::HigherModes qs(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 64, synth::BetweenSamples::Exact, 10.0 / kDt);
    EXPECT_EQ(all.quasiStaticModes(), 0);
    EXPECT_EQ(qs.dynamicModes(), 3);
    EXPECT_EQ(qs.quasiStaticModes(), 3);
    EXPECT_EQ(qs.modes(), 6);
    // The stiff modes' static displacement alone (the scale of what is approximated).
    const Modes3 low;
    synth::HigherModes lows(low.omega, low.zeta, low.mass, low.part, low.rows, kDt, 64);
    all.setWindow(all.initialState(), u);
    qs.setWindow(qs.initialState(), u);
    lows.setWindow(lows.initialState(), u);
    double worst = 0, scale = 0, rate = 0;
    for (int i = 8 * 8; i < 58 * 8; ++i) {  // after the start (a step from rest: a transient)
      const double t = i * kDt / 8 + 0.3 * kDt / 8;
      double wa[2], va[2], wq[2], vq[2], wl[2], vl[2];
      all.at(t, wa, va);
      qs.at(t, wq, vq);
      lows.at(t, wl, vl);
      // ẇ is the derivative of w (central difference within the interval, h = dt/1000).
      const double h = kDt / 1000;
      double wp[2], wm[2], dummy[2];
      qs.at(t + h, wp, dummy);
      qs.at(t - h, wm, dummy);
      for (int g = 0; g < 2; ++g) {
        worst = std::max(worst, std::abs(wq[g] - wa[g]));
        scale = std::max(scale, std::abs(wq[g] - wl[g]));
        rate = std::max(rate, std::abs((wp[g] - wm[g]) / (2 * h) - vq[g]) / std::max(std::abs(vq[g]), 1e-300));
      }
    }
    err.push_back(worst / scale);
    std::printf("stiff modes at ω·dt ≥ %.0f: quasi-static displacement %.3e of their static share from the exact "
                "response; ẇ against dw/dt %.1e\n", 40.0 * stiff, err.back(), rate);
    EXPECT_GT(scale, 0.0);
    EXPECT_LT(err.back(), 1e-3);
    EXPECT_LT(rate, 1e-6);
  }
  EXPECT_GT(err[0] / err[1], 2.0);
}

TEST(HigherModes, EveryModeQuasiStaticIsTheStaticFlexibilityOfTheHeldInputs) {
  // No exact mode left: w = Σ rows·part·u/(ω²M) with u held linearly, ẇ its slope.
  const Modes6 s(1.0);
  synth::HigherModes qs(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 64, synth::BetweenSamples::Exact, 1.0);
  EXPECT_EQ(qs.dynamicModes(), 0);
  const stream::Chunk u = inputs(0, 20);
  qs.setWindow(qs.initialState(), u);
  Eigen::MatrixXd flex = Eigen::MatrixXd::Zero(2, 2);
  for (int j = 0; j < 6; ++j) flex += s.rows.col(j) * s.part.row(j) / (s.omega(j) * s.omega(j) * s.mass(j));
  for (double t : {2.0 * kDt, 5.25 * kDt, 11.9 * kDt}) {
    const long k = static_cast<long>(std::floor(t / kDt + 1e-9));
    const double a = t / kDt - static_cast<double>(k);
    const Eigen::Vector2d u0 = u.data.row(k).transpose(), u1 = u.data.row(k + 1).transpose();
    const Eigen::Vector2d w = flex * ((1 - a) * u0 + a * u1), wd = flex * (u1 - u0) / kDt;
    double got[2], gotd[2];
    qs.at(t, got, gotd);
    for (int g = 0; g < 2; ++g) {
      EXPECT_NEAR(got[g], w(g), 1e-14 * std::abs(w(g))) << t;
      EXPECT_NEAR(gotd[g], wd(g), 1e-12 * std::abs(wd(g))) << t;
    }
  }
}

namespace {

// Modes3 with its fastest mode at ω·dt = 3.1, below the sample grid's Nyquist frequency:
// the exact response between samples is the Hermite polynomial of the derivatives.
struct Modes3Nyquist : Modes3 {
  Modes3Nyquist() { omega(2) = 3.1 / kDt; }
};

}  // namespace

TEST(HigherModes, BelowNyquistTheExactResponseIsTheHermitePolynomialOfTheModalDerivatives) {
  // Every dynamic mode at ω·dt ≤ π: between samples, the two-point Hermite polynomial of
  // the attachments' derivatives at both ends (from the sample states by the modal
  // equation). Against RK4 at dt/2000 from rest, as the series and trigonometric response
  // is (1e-11 of the largest); a window above 64 samples (its derivatives projected from
  // the stepped states) against one of 64 (convolved) to round-off; any order of requests
  // the same bits.
  const Modes3Nyquist s;
  synth::HigherModes hm(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 64);
  synth::HigherModes swept(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 100);
  ASSERT_GE(hm.polynomialOrder(), 2);
  EXPECT_EQ(swept.polynomialOrder(), hm.polynomialOrder());
  const stream::Chunk u = inputs(0, 40);
  hm.setWindow(hm.initialState(), u);
  swept.setWindow(swept.initialState(), u);
  const Apart ap = againstReference(
      s, u, hm, {0.0, 3 * kDt, 3.3 * kDt, 10.71 * kDt, 17.02 * kDt, 25.5 * kDt, 31.97 * kDt, 38.9 * kDt, 39 * kDt},
      &swept);
  const double worst = ap.worst, scale = ap.scale, worst_v = ap.worst_v, scale_v = ap.scale_v, apart = ap.other;
  std::printf("degree %d polynomial against RK4 at dt/2000: displacement %.3e, velocity %.3e of their largest; "
              "swept against convolved %.1e\n",
              2 * hm.polynomialOrder() + 1, worst / scale, worst_v / scale_v, apart);
  EXPECT_GT(scale, 0.0);
  EXPECT_LT(worst, 1e-11 * scale);
  EXPECT_LT(worst_v, 1e-11 * scale_v);
  EXPECT_LT(apart, 1e-12);
  // Requests in any order: the same bits (each interval's polynomial is made once).
  expectAnyOrderTheSameBits(hm, u);
}

TEST(HigherModes, ThePolynomialsDegreeIsTheLeastItsErrorBoundAllows) {
  // One undamped mode swinging freely from q = 1 at sample 0: w = cos ω·t exactly. At
  // ω·dt = π the bound (π/2)^(2P+2)/(2P+2)! is 6.5e-11 at P = 7 and 5.3e-13 at P = 8:
  // the order is 8, and the polynomial's error is within its bound; above π no
  // polynomial (the series and the trigonometric response), as exact.
  for (double theta : {3.14159, 3.2}) {
    const Eigen::VectorXd omega{{theta / kDt}}, zeta{{0.0}}, mass{{1.0}};
    const Eigen::MatrixXd part{{1.0}}, rows{{1.0}};
    synth::HigherModes hm(omega, zeta, mass, part, rows, kDt, 16);
    EXPECT_EQ(hm.polynomialOrder(), theta < 3.1416 ? 8 : 0) << theta;
    synth::HigherModesState st = hm.initialState();
    st.step = 1;
    st.x(0, 0) = 1.0;  // q at sample 0; q̇ = 0, no input
    stream::Chunk u(16, 1, kDt);
    u.first_step = 1;
    u.rows = 16;
    u.data.setZero();
    hm.setWindow(st, u);
    double worst = 0, worst_v = 0;
    for (int i = 0; i <= 15 * 64; ++i) {
      const double t = i * kDt / 64;
      double w, wd;
      hm.at(t, &w, &wd);
      worst = std::max(worst, std::abs(w - std::cos(omega(0) * t)));
      worst_v = std::max(worst_v, std::abs(wd + omega(0) * std::sin(omega(0) * t)) / omega(0));
    }
    std::printf("ω·dt = %g (order %d): %.2e, rate %.2e of the amplitude\n", theta, hm.polynomialOrder(), worst,
                worst_v);
    EXPECT_LT(worst, 5.3e-13 + 2e-15) << theta;
    EXPECT_LT(worst_v, 1e-11) << theta;
  }
}

TEST(HigherModes, FollowingTheStrutForcesAsTheyAreToldIsTheResponseToTheInputsSoFarAndTheirParabola) {
  // A causal pass (follow()): the window set with its inputs on a parabola from the
  // start's (at rest), then told each sample's strut forces (less the offsets) in time
  // order. Before anything is told, the response is that to the window as set; after
  // sample k is told, that to the true inputs up to it and after it to the parabola
  // through samples k − 2, k − 1 and k (the start's input counted, the line through it
  // and sample 0 after that one): each the same, to round-off, as a window set with those
  // inputs whole (polynomial and cubic between samples). Some samples are told wrong
  // first and then again: the second telling replaces the first.
  const Modes3Nyquist s;
  const double off[2] = {120.0, -80.0};
  const stream::Chunk u = inputs(0, 40);
  for (const auto between : {synth::BetweenSamples::Exact, synth::BetweenSamples::Hermite}) {
    synth::HigherModes hm(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 48);
    synth::HigherModes ref(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 48);
    ASSERT_TRUE(hm.canFollow());
    hm.setBetween(between);
    ref.setBetween(between);
    stream::Chunk start = u;
    for (int i = 0; i < u.rows; ++i) {
      const double h = i + 1.0;  // samples after the start's
      start.data(i, 0) = 3.0 * h - 0.25 * h * (h + 1.0) / 2.0;
      start.data(i, 1) = -2.0 * h + 0.5 * h * (h + 1.0) / 2.0;
    }
    hm.setWindow(hm.initialState(), start);
    ref.setWindow(ref.initialState(), start);
    hm.follow(off, 2);
    double worst = 0.0, scale = 0.0;
    auto compare = [&](double t) { accumulateDifference(hm, ref, t, worst, scale); };
    for (double t : {0.5 * kDt, 7.25 * kDt, 30.0 * kDt}) compare(t);  // before anything is told
    for (int k = 0; k < u.rows; ++k) {
      const double f[2] = {u.data(k, 0) + off[0], u.data(k, 1) + off[1]};
      if (k % 5 == 2) {
        const double wrong[2] = {f[0] + 37.0, f[1] - 11.0};
        hm.sampled(k, wrong);
        double w[2], wd[2];
        hm.at((k + 0.5) * kDt, w, wd);  // its rows and polynomial made with the wrong one
      }
      hm.sampled(k, f);
      if (k % 7 != 3 && k != 0 && k != 1) continue;
      // The inputs as hm sees them now: the true ones to k, then their parabola.
      stream::Chunk seen = u;
      for (int g = 0; g < 2; ++g) {
        auto told = [&](int i) { return i >= 0 ? u.data(i, g) : 0.0; };
        const double d1 = told(k) - told(k - 1), d2 = k >= 1 ? d1 - (told(k - 1) - told(k - 2)) : 0.0;
        for (int i = k + 1; i < u.rows; ++i) {
          const double h = i - k;
          seen.data(i, g) = told(k) + d1 * h + d2 * h * (h + 1.0) / 2.0;
        }
      }
      ref.setWindow(ref.initialState(), seen);
      for (double t : {(k - 0.6) * kDt, k * kDt, (k + 0.3) * kDt, (k + 2.7) * kDt, (k + 5.5) * kDt}) {
        if (t < 0 || t > u.rows * kDt) continue;  // the window and the next one's first sample
        compare(t);
      }
    }
    hm.follow(nullptr, 0);
    std::printf("%s: causal against whole windows %.2e of the largest\n",
                between == synth::BetweenSamples::Exact ? "polynomial" : "cubic", worst / scale);
    EXPECT_GT(scale, 0.0);
    EXPECT_LT(worst, 1e-13 * scale);
  }
  // One built for long windows (its samples stepped, not convolved) cannot follow.
  synth::HigherModes swept(s.omega, s.zeta, s.mass, s.part, s.rows, kDt, 100);
  EXPECT_FALSE(swept.canFollow());
  EXPECT_THROW(swept.follow(off, 2), std::logic_error);
}
