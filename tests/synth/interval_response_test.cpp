// The exact in-interval response of linear modes (IntervalResponse, issue 15): against
// the recurrence at τ = h, a fine integration and the sub-step recurrence inside, its
// rate against the derivative of its value, small ω·τ without cancellation, rigid modes,
// no allocation per call, refused inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>
#include <stdexcept>
#include <vector>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "taxidyn/synth/interval_response.hpp"
#include "taxidyn/synth/mode_recurrence.hpp"

using namespace taxidyn;
using synth::IntervalResponse;

namespace {

constexpr double kH = 2.5e-4;  // the reference runs' sample step [s]

struct Modes {
  Eigen::VectorXd omega, zeta, mass;
};

// ω·h from 1e-4 to 3 (both sides of the series/trigonometric switch at 2), ζ in
// {0, 0.02, 0.3}, and a rigid mode; generalized masses 0.5 … 50.
Modes testModes() {
  const std::vector<double> wh = {1e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0, 1.5, 1.99, 2.0, 2.01, 2.5, 3.0};
  const std::vector<double> zs = {0.0, 0.02, 0.3};
  std::vector<double> w, z, m;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> lm(std::log(0.5), std::log(50.0));
  for (double x : wh)
    for (double zz : zs) {
      w.push_back(x / kH);
      z.push_back(zz);
      m.push_back(std::exp(lm(rng)));
    }
  w.push_back(0.0);  // rigid
  z.push_back(0.0);
  m.push_back(3.0);
  Modes r;
  r.omega = Eigen::Map<Eigen::VectorXd>(w.data(), w.size());
  r.zeta = Eigen::Map<Eigen::VectorXd>(z.data(), z.size());
  r.mass = Eigen::Map<Eigen::VectorXd>(m.data(), m.size());
  return r;
}

// Random interval data at the interval's natural scale: q ~ 1, q̇ ~ 1/h, f ~ M/h² (the
// force that moves a free mass by ~1 over the interval: at low ω·h its static deflection
// f/k is 1/(ω·h)² larger, the case where a particular solution cancels digits).
struct Interval {
  Eigen::MatrixXd x;  // 2 × modes
  Eigen::VectorXd f0, f1;
};
Interval randomInterval(const Modes& md, std::mt19937& rng) {
  std::normal_distribution<double> g;
  const int m = static_cast<int>(md.omega.size());
  Interval iv{Eigen::MatrixXd(2, m), Eigen::VectorXd(m), Eigen::VectorXd(m)};
  for (int j = 0; j < m; ++j) {
    iv.x(0, j) = g(rng);
    iv.x(1, j) = g(rng) / kH;
    iv.f0(j) = g(rng) * md.mass(j) / (kH * kH);
    iv.f1(j) = g(rng) * md.mass(j) / (kH * kH);
  }
  return iv;
}

// Mode j's state at τ by the recurrence over the sub-step [0, τ] (exact: the force is
// linear, its end value is f(τ)), and the scale of the terms that make it up,
// |A||x0| + |B0||f0| + |B1||f(τ)| per component: the error measures are relative to it.
struct Ref2 {
  Eigen::Vector2d x, scale;
};
Ref2 subStep(const Modes& md, const Interval& iv, int j, double tau) {
  const synth::ModeRecurrence r = synth::discretize(md.omega(j), md.zeta(j), md.mass(j), tau);
  const double ft = iv.f0(j) + (iv.f1(j) - iv.f0(j)) * tau / kH;
  const Eigen::Vector2d x0 = iv.x.col(j);
  Ref2 o;
  o.x = r.a * x0 + r.b0 * iv.f0(j) + r.b1 * ft;
  o.scale = r.a.cwiseAbs() * x0.cwiseAbs() + r.b0.cwiseAbs() * std::abs(iv.f0(j)) + r.b1.cwiseAbs() * std::abs(ft);
  return o;
}

// RK4 in long double of q̈ = (f(t)/M) − 2ζωq̇ − ω²q from 0 to τ in `n` substeps.
Eigen::Vector2d rk4(const Modes& md, const Interval& iv, int j, double tau, int n) {
  using L = long double;
  const L w = md.omega(j), s = w == 0 ? 0.0L : (L)md.zeta(j) * w, im = 1.0L / md.mass(j);
  const L a0 = iv.f0(j) * im, a1 = ((L)iv.f1(j) - iv.f0(j)) * im / kH;
  auto acc = [&](L t, L q, L v) { return a0 + a1 * t - 2 * s * v - w * w * q; };
  L q = iv.x(0, j), v = iv.x(1, j), t = 0;
  const L dt = (L)tau / n;
  for (int i = 0; i < n; ++i) {
    const L k1q = v, k1v = acc(t, q, v);
    const L k2q = v + dt / 2 * k1v, k2v = acc(t + dt / 2, q + dt / 2 * k1q, v + dt / 2 * k1v);
    const L k3q = v + dt / 2 * k2v, k3v = acc(t + dt / 2, q + dt / 2 * k2q, v + dt / 2 * k2v);
    const L k4q = v + dt * k3v, k4v = acc(t + dt, q + dt * k3q, v + dt * k3v);
    q += dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    t = (L)tau * (i + 1) / n;
  }
  return {(double)q, (double)v};
}

double relErr(const Eigen::Vector2d& got, const Ref2& ref) {
  return std::max(std::abs(got(0) - ref.x(0)) / ref.scale(0), std::abs(got(1) - ref.x(1)) / ref.scale(1));
}

const std::vector<double> kInterior = {1e-3, 0.05, 0.1, 0.37, 0.5, 0.73, 0.999};  // τ/h

}  // namespace

// At τ = h, every mode's state is discretize()'s recurrence x1 = A x0 + B0 f0 + B1 f1.
TEST(IntervalResponse, EndStateIsTheRecurrence) {
  const Modes md = testModes();
  const int m = static_cast<int>(md.omega.size());
  IntervalResponse ir(md.omega, md.zeta, md.mass, Eigen::MatrixXd::Identity(m, m), kH);
  EXPECT_GT(ir.seriesModes(), 0);
  EXPECT_LT(ir.seriesModes(), m);
  std::mt19937 rng(11);
  Eigen::MatrixXd xe(2, m);
  double worst = 0, worst_rk = 0, worst_rec_rk = 0;
  for (int trial = 0; trial < 50; ++trial) {
    Interval iv = randomInterval(md, rng);
    if (trial % 5 == 0) iv.x.setZero();  // from rest: pure forced response
    ir.begin(iv.x, iv.f0, iv.f1);
    ir.endState(xe);
    for (int j = 0; j < m; ++j) {
      const Ref2 ref = subStep(md, iv, j, kH);
      const double e = relErr(xe.col(j), ref);
      worst = std::max(worst, e);
      EXPECT_LE(e, 1e-12) << "mode " << j << " ωh " << md.omega(j) * kH << " ζ " << md.zeta(j);
      if (trial < 3) {  // both against a fine RK4 in long double: which one is off
        const Ref2 fine{rk4(md, iv, j, kH, 10000), ref.scale};
        worst_rk = std::max(worst_rk, relErr(xe.col(j), fine));
        worst_rec_rk = std::max(worst_rec_rk, relErr(ref.x, fine));
        EXPECT_LE(relErr(xe.col(j), fine), 1e-10);
      }
    }
  }
  std::cout << "[ worst ] end state against the recurrence: " << worst << "; against RK4 " << worst_rk
            << " (the recurrence against RK4: " << worst_rec_rk << ")\n";
}

// Inside the interval: against a fine RK4 (h/10000-ish substeps, long double) to 1e-10,
// and against the recurrence over [0, τ] with end force f(τ) to 1e-12.
TEST(IntervalResponse, InteriorStateIsExact) {
  const Modes md = testModes();
  const int m = static_cast<int>(md.omega.size());
  IntervalResponse ir(md.omega, md.zeta, md.mass, Eigen::MatrixXd::Identity(m, m), kH);
  std::mt19937 rng(12);
  Eigen::MatrixXd xt(2, m);
  double worst_rk = 0, worst_rec = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const Interval iv = randomInterval(md, rng);
    ir.begin(iv.x, iv.f0, iv.f1);
    for (double s : kInterior) {
      const double tau = s * kH;
      ir.state(tau, xt);
      for (int j = 0; j < m; ++j) {
        const Ref2 ref = subStep(md, iv, j, tau);
        const double e = relErr(xt.col(j), ref);
        worst_rec = std::max(worst_rec, e);
        EXPECT_LE(e, 1e-12) << "mode " << j << " ωh " << md.omega(j) * kH << " ζ " << md.zeta(j) << " τ/h " << s;
        if (trial < 2) {
          const Ref2 fine{rk4(md, iv, j, tau, std::max(100, static_cast<int>(10000 * s))), ref.scale};
          const double ef = relErr(xt.col(j), fine);
          worst_rk = std::max(worst_rk, ef);
          EXPECT_LE(ef, 1e-10) << "mode " << j << " τ/h " << s;
        }
      }
      // The outputs (C = I here) are the states' q, their rates the q̇.
      Eigen::VectorXd y(m), yd(m);
      ir.eval(tau, y, yd);
      for (int j = 0; j < m; ++j) {
        EXPECT_NEAR(y(j), xt(0, j), 1e-13 * subStep(md, iv, j, tau).scale(0));
        EXPECT_NEAR(yd(j), xt(1, j), 1e-13 * subStep(md, iv, j, tau).scale(1));
      }
    }
  }
  std::cout << "[ worst ] interior against the sub-step recurrence: " << worst_rec
            << ", against RK4: " << worst_rk << "\n";
}

// With the series up to ω·h = π (what the iterative hybrid's exact modes use: every
// mode below the sample grid's Nyquist frequency), the modes at 2 < ω·h ≤ π are summed
// as series too, as exact as the trigonometric form (the terms add to ≤ e^π ≈ 23 times
// the result).
TEST(IntervalResponse, TheSeriesUpToPiIsAsExact) {
  Modes md = testModes();
  const int m = static_cast<int>(md.omega.size());
  md.omega(m - 2) = 3.14159 / kH;  // one mode just below the limit, in place of one at 3.0
  IntervalResponse ir(md.omega, md.zeta, md.mass, Eigen::MatrixXd::Identity(m, m), kH, Eigen::MatrixXd(), 3.1416);
  int above2 = 0;
  for (int j = 0; j < m; ++j) above2 += md.omega(j) * kH > 2.0;
  EXPECT_EQ(ir.seriesModes(), m);
  EXPECT_GT(above2, 3);
  std::mt19937 rng(21);
  Eigen::MatrixXd xt(2, m);
  double worst = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const Interval iv = randomInterval(md, rng);
    ir.begin(iv.x, iv.f0, iv.f1);
    for (double s : kInterior) {
      ir.state(s * kH, xt);
      Eigen::VectorXd y(m), yd(m);
      ir.eval(s * kH, y, yd);
      for (int j = 0; j < m; ++j) {
        const Ref2 ref = subStep(md, iv, j, s * kH);
        const double e = relErr(xt.col(j), ref);
        const double ey = relErr(Eigen::Vector2d(y(j), yd(j)), ref);
        worst = std::max({worst, e, ey});
        EXPECT_LE(std::max(e, ey), 1e-12) << "mode " << j << " ωh " << md.omega(j) * kH << " τ/h " << s;
      }
    }
  }
  std::cout << "[ worst ] series to ωh = π against the sub-step recurrence: " << worst << "\n";
  EXPECT_THROW(IntervalResponse(md.omega, md.zeta, md.mass, Eigen::MatrixXd::Identity(m, m), kH, Eigen::MatrixXd(), 4.0),
               std::invalid_argument);
}

// A few outputs mixing all modes: y = C q and ẏ = C q̇ of the per-mode states, relative to
// Σ_j |C_rj|·scale_j.
TEST(IntervalResponse, OutputsAreTheWeightedSums) {
  const Modes md = testModes();
  const int m = static_cast<int>(md.omega.size());
  std::mt19937 rng(13);
  std::normal_distribution<double> g;
  Eigen::MatrixXd c(3, m);
  for (int i = 0; i < c.size(); ++i) c.data()[i] = g(rng);
  IntervalResponse ir(md.omega, md.zeta, md.mass, c, kH);
  Eigen::MatrixXd xt(2, m);
  Eigen::VectorXd y(3), yd(3);
  double worst = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const Interval iv = randomInterval(md, rng);
    ir.begin(iv.x, iv.f0, iv.f1);
    for (double s : kInterior) {
      const double tau = s * kH;
      ir.eval(tau, y.data(), yd.data());
      for (int r = 0; r < 3; ++r) {
        double ref_q = 0, ref_v = 0, sc_q = 0, sc_v = 0;
        for (int j = 0; j < m; ++j) {
          const Ref2 rf = subStep(md, iv, j, tau);
          ref_q += c(r, j) * rf.x(0);
          ref_v += c(r, j) * rf.x(1);
          sc_q += std::abs(c(r, j)) * rf.scale(0);
          sc_v += std::abs(c(r, j)) * rf.scale(1);
        }
        const double e = std::max(std::abs(y(r) - ref_q) / sc_q, std::abs(yd(r) - ref_v) / sc_v);
        worst = std::max(worst, e);
        EXPECT_LE(e, 1e-12) << "output " << r << " τ/h " << s;
      }
    }
  }
  std::cout << "[ worst ] outputs against C·(sub-step recurrence): " << worst << "\n";
}

// Given the participation, beginInputs(x, u0, u1) is begin(x, P·u0, P·u1): the series
// modes' forces summed per input at set-up instead of per mode at every interval. The
// outputs and the states agree to round-off of the two summation orders.
TEST(IntervalResponse, InputsThroughTheParticipationAreTheirModalForces) {
  const Modes md = testModes();
  const int m = static_cast<int>(md.omega.size()), ni = 3;
  std::mt19937 rng(17);
  std::normal_distribution<double> g;
  Eigen::MatrixXd c(2, m), p(m, ni);
  for (int i = 0; i < c.size(); ++i) c.data()[i] = g(rng);
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < ni; ++i) p(j, i) = g(rng) * md.mass(j) / (kH * kH);
  IntervalResponse viaForces(md.omega, md.zeta, md.mass, c, kH), viaInputs(md.omega, md.zeta, md.mass, c, kH, p);
  EXPECT_EQ(viaInputs.inputs(), ni);
  Eigen::MatrixXd xa(2, m), xb(2, m);
  double worst = 0;
  for (int trial = 0; trial < 10; ++trial) {
    Interval iv = randomInterval(md, rng);
    Eigen::VectorXd u0(ni), u1(ni);
    for (int i = 0; i < ni; ++i) u0(i) = g(rng), u1(i) = g(rng);
    iv.f0 = p * u0;
    iv.f1 = p * u1;
    viaForces.begin(iv.x, iv.f0, iv.f1);
    viaInputs.beginInputs(iv.x.data(), u0.data(), u1.data());
    for (double s : kInterior) {
      double ya[2], yda[2], yb[2], ydb[2];
      viaForces.eval(s * kH, ya, yda);
      viaInputs.eval(s * kH, yb, ydb);
      for (int r = 0; r < 2; ++r) {
        // Scale: the outputs' terms, Σ|C|·(|q| + h|q̇|) of the per-mode states.
        viaForces.state(s * kH, xa);
        double sq = 0, sv = 0;
        for (int j = 0; j < m; ++j) sq += std::abs(c(r, j) * xa(0, j)), sv += std::abs(c(r, j) * xa(1, j));
        worst = std::max({worst, std::abs(ya[r] - yb[r]) / sq, std::abs(yda[r] - ydb[r]) / sv});
      }
      viaForces.state(s * kH, xa);
      viaInputs.state(s * kH, xb);
      for (int j = 0; j < m; ++j) {
        for (int k = 0; k < 2; ++k) {
          const double d = std::abs(xa(k, j) - xb(k, j)) / std::max(std::abs(xa(k, j)), 1e-300);
          worst = std::max(worst, std::min(d, std::abs(xa(k, j) - xb(k, j)) / (k ? 1.0 / kH : 1.0)));
        }
      }
    }
  }
  std::cout << "[ worst ] inputs against their modal forces: " << worst << "\n";
  EXPECT_LT(worst, 1e-12);
  EXPECT_THROW(IntervalResponse(md.omega, md.zeta, md.mass, c, kH, Eigen::MatrixXd::Ones(m + 1, 2)),
               std::invalid_argument);
}

// ẏ against the central difference (y(τ+δ) − y(τ−δ))/(2δ), δ = 1e-3·h. Its error is the
// truncation δ²/6·|y'''(ξ)|, ξ within δ of τ, plus the values' error ε_y·S/δ (S = Σ|C||q|-
// like scale of y, ε_y ≤ 1e-12 by the tests above). y''' is computed exactly from the
// ODE (q̈ = a0 + a1τ − 2σq̇ − ω²q, q''' = a1 − 2σq̈ − ω²q̇) at τ − δ, τ, τ + δ; the bound
// takes their maximum × 1.01 (its change over 2δ is O(δ·y'''')). Tolerance:
//   tol = 1.01·δ²/6·max|y'''| + 1e-12·S/δ.
TEST(IntervalResponse, RateIsTheDerivative) {
  const Modes md = testModes();
  const int m = static_cast<int>(md.omega.size());
  std::mt19937 rng(14);
  std::normal_distribution<double> g;
  Eigen::MatrixXd c(2, m);
  for (int i = 0; i < c.size(); ++i) c.data()[i] = g(rng);
  IntervalResponse ir(md.omega, md.zeta, md.mass, c, kH);
  const double d = 1e-3 * kH;
  Eigen::MatrixXd xt(2, m);
  double worst_ratio = 0, worst_rel = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const Interval iv = randomInterval(md, rng);
    ir.begin(iv.x, iv.f0, iv.f1);
    for (double s : {0.01, 0.2, 0.5, 0.8, 0.99}) {
      const double tau = s * kH;
      double yp[2], ym[2], y0[2], yd[2];
      ir.eval(tau + d, yp, nullptr);
      ir.eval(tau - d, ym, nullptr);
      ir.eval(tau, y0, yd);
      double y3[2] = {0, 0}, sc[2] = {0, 0}, sv[2] = {0, 0};
      for (double t : {tau - d, tau, tau + d}) {
        ir.state(t, xt);
        for (int r = 0; r < 2; ++r) {
          double acc3 = 0, accs = 0, accv = 0;
          for (int j = 0; j < m; ++j) {
            const double w = md.omega(j), sg = md.zeta(j) * w, im = 1.0 / md.mass(j);
            const double a0 = iv.f0(j) * im, a1 = (iv.f1(j) - iv.f0(j)) * im / kH;
            const double q = xt(0, j), v = xt(1, j);
            const double acc = a0 + a1 * t - 2 * sg * v - w * w * q;
            acc3 += c(r, j) * (a1 - 2 * sg * acc - w * w * v);
            const Ref2 rf = subStep(md, iv, j, t);
            accs += std::abs(c(r, j)) * rf.scale(0);
            accv += std::abs(c(r, j)) * rf.scale(1);
          }
          y3[r] = std::max(y3[r], std::abs(acc3));
          sc[r] = std::max(sc[r], accs);
          sv[r] = std::max(sv[r], accv);
        }
      }
      for (int r = 0; r < 2; ++r) {
        const double cd = (yp[r] - ym[r]) / (2 * d);
        const double tol = 1.01 * d * d / 6 * y3[r] + 1e-12 * sc[r] / d;
        const double err = std::abs(cd - yd[r]);
        worst_ratio = std::max(worst_ratio, err / tol);
        worst_rel = std::max(worst_rel, err / sv[r]);
        EXPECT_LE(err, tol) << "output " << r << " τ/h " << s;
      }
    }
  }
  std::cout << "[ worst ] rate against the central difference: error/tolerance " << worst_ratio
            << ", error/(Σ|C|·scale of q̇) " << worst_rel << "\n";
}

// ω·h = 1e-6: against the Taylor expansion about the rigid motion (long double, terms
// to τ^7, the next ≲ (ωh)^6 of the first ones) to 1e-9; a naive particular + homogeneous
// solution in double (α = a0/ω² − 2σa1/ω⁴, …) loses ~(ω·h)^−2·ε here and fails it.
TEST(IntervalResponse, SmallOmegaTauDoesNotCancel) {
  using L = long double;
  std::mt19937 rng(15);
  std::normal_distribution<double> g;
  double worst = 0, worst_naive = 0;
  for (double z : {0.0, 0.02, 0.3}) {
    const double w = 1e-6 / kH, M = 2.0;
    IntervalResponse ir(Eigen::VectorXd::Constant(1, w), Eigen::VectorXd::Constant(1, z),
                        Eigen::VectorXd::Constant(1, M), Eigen::MatrixXd::Ones(1, 1), kH);
    EXPECT_EQ(ir.seriesModes(), 1);
    for (int trial = 0; trial < 20; ++trial) {
      Eigen::MatrixXd x(2, 1);
      x << g(rng), g(rng) / kH;
      Eigen::VectorXd f0(1), f1(1);
      f0 << g(rng) * M / (kH * kH);
      f1 << g(rng) * M / (kH * kH);
      if (trial % 4 == 0) x.setZero();
      ir.begin(x, f0, f1);
      for (double s : {1e-3, 0.3, 1.0}) {
        const double tau = s * kH;
        double y, yd;
        ir.eval(tau, &y, &yd);
        // Taylor coefficients c_k of q in τ, written out from the ODE.
        const L sg = (L)z * w, w2 = (L)w * w, a0 = f0(0) / (L)M, a1 = ((L)f1(0) - f0(0)) / M / kH;
        L c[8];
        c[0] = x(0, 0);
        c[1] = x(1, 0);
        c[2] = (a0 - 2 * sg * c[1] - w2 * c[0]) / 2;
        c[3] = (a1 - 2 * sg * 2 * c[2] - w2 * c[1]) / 6;
        for (int k = 2; k <= 5; ++k) c[k + 2] = -(2 * sg * (k + 1) * c[k + 1] + w2 * c[k]) / ((k + 2) * (k + 1));
        L q = 0, v = 0, sq = 0, sv = 0, t = tau;
        for (int k = 7; k >= 0; --k) q = q * t + c[k];
        for (int k = 7; k >= 1; --k) v = v * t + k * c[k];
        L tk = 1;
        for (int k = 0; k <= 7; ++k, tk *= t) sq += std::abs(c[k] * tk);
        tk = 1;
        for (int k = 1; k <= 7; ++k, tk *= t) sv += std::abs(k * c[k] * tk);
        const double e = std::max(std::abs(y - (double)q) / (double)sq, std::abs(yd - (double)v) / (double)sv);
        worst = std::max(worst, e);
        EXPECT_LE(e, 1e-9) << "ζ " << z << " τ/h " << s;
        // The naive closed form in double, for contrast.
        const double wd = w * std::sqrt(1 - z * z), sgd = z * w;
        const double be = (double)a1 / (w * w), al = ((double)a0 - 2 * sgd * be) / (w * w);
        const double p = x(0, 0) - al, qq = (x(1, 0) - be + sgd * p) / wd;
        const double qn = std::exp(-sgd * tau) * (p * std::cos(wd * tau) + qq * std::sin(wd * tau)) + al + be * tau;
        worst_naive = std::max(worst_naive, std::abs(qn - (double)q) / (double)sq);
      }
    }
  }
  std::cout << "[ worst ] ωh = 1e-6 against the Taylor expansion: " << worst
            << " (the naive closed form: " << worst_naive << ")\n";
  EXPECT_GT(worst_naive, 1e-6);  // the test would catch the cancellation
}

// ω = 0: q = q0 + q̇0τ + f0τ²/(2M) + (f1 − f0)τ³/(6Mh), exactly (to round-off).
TEST(IntervalResponse, RigidModeIsTheCubic) {
  const double M = 4.0;
  IntervalResponse ir(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, 0.02),
                      Eigen::VectorXd::Constant(1, M), Eigen::MatrixXd::Ones(1, 1), kH);
  std::mt19937 rng(16);
  std::normal_distribution<double> g;
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd x(2, 1);
    x << g(rng), g(rng) / kH;
    Eigen::VectorXd f0(1), f1(1);
    f0 << g(rng) * M / (kH * kH);
    f1 << g(rng) * M / (kH * kH);
    ir.begin(x, f0, f1);
    for (double s : {0.0, 0.25, 0.6, 1.0}) {
      const double t = s * kH;
      double y, yd;
      ir.eval(t, &y, &yd);
      const double df = f1(0) - f0(0);
      const double q = x(0, 0) + x(1, 0) * t + f0(0) * t * t / (2 * M) + df * t * t * t / (6 * M * kH);
      const double v = x(1, 0) + f0(0) * t / M + df * t * t / (2 * M * kH);
      const double sq = std::abs(x(0, 0)) + std::abs(x(1, 0) * t) + std::abs(f0(0) * t * t / (2 * M)) +
                        std::abs(df * t * t * t / (6 * M * kH));
      const double sv = std::abs(x(1, 0)) + std::abs(f0(0) * t / M) + std::abs(df * t * t / (2 * M * kH));
      const double e = std::max(std::abs(y - q) / sq, std::abs(yd - v) / sv);
      worst = std::max(worst, e);
      EXPECT_LE(e, 1e-14);
    }
  }
  std::cout << "[ worst ] rigid mode against the cubic: " << worst << "\n";
}

// begin(), eval() and state() allocate nothing once constructed (plain matrix arguments).
TEST(IntervalResponse, NoAllocationPerCall) {
  const int m = 100;
  Eigen::VectorXd w(m), z(m), M(m);
  for (int j = 0; j < m; ++j) {
    w(j) = (j == 0 ? 0.0 : 40.0 * j);  // ω·h up to ~1: series; a few above 2 below
    z(j) = 0.02;
    M(j) = 1.0 + j;
  }
  for (int j = 90; j < m; ++j) w(j) = (2.5 + 0.1 * (j - 90)) / kH;  // trigonometric
  Eigen::MatrixXd c = Eigen::MatrixXd::Ones(2, m);
  IntervalResponse ir(w, z, M, c, kH, Eigen::MatrixXd::Ones(m, 2));
  EXPECT_EQ(ir.seriesModes(), 90);
  const double u0[2] = {1.0, -2.0}, u1[2] = {0.5, 3.0};
  Eigen::MatrixXd x = Eigen::MatrixXd::Ones(2, m), xe(2, m);
  Eigen::VectorXd f0 = Eigen::VectorXd::Ones(m), f1 = Eigen::VectorXd::Constant(m, 2.0);
  double y[2], yd[2], sum = 0;
  taxidyn::testing::g_news = 0;
  taxidyn::testing::g_count = true;
  for (int n = 0; n < 100; ++n) {
    ir.begin(x, f0, f1);
    for (int i = 0; i <= 10; ++i) {
      ir.eval(kH * i / 10.0, y, yd);
      sum += y[0] + yd[1];
    }
    ir.beginInputs(x.data(), u0, u1);
    ir.eval(0.5 * kH, y, yd);
    sum += y[1];
    ir.endState(xe);
    x = xe;
  }
  taxidyn::testing::g_count = false;
  EXPECT_EQ(taxidyn::testing::g_news.load(), 0);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(IntervalResponse, RefusesWhatItDoesNotHandle) {
  const Eigen::VectorXd w = Eigen::VectorXd::Constant(1, 100.0), M = Eigen::VectorXd::Ones(1);
  const Eigen::MatrixXd c = Eigen::MatrixXd::Ones(1, 1);
  for (double z : {1.0, 1.5, -0.1}) {
    try {
      IntervalResponse ir(w, Eigen::VectorXd::Constant(1, z), M, c, kH);
      ADD_FAILURE() << "ζ = " << z << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("zeta"), std::string::npos) << e.what();
    }
  }
  const Eigen::VectorXd z = Eigen::VectorXd::Constant(1, 0.02);
  EXPECT_THROW(IntervalResponse(w, z, M, Eigen::MatrixXd::Ones(1, 2), kH), std::invalid_argument);
  EXPECT_THROW(IntervalResponse(w, z, Eigen::VectorXd::Zero(1), c, kH), std::invalid_argument);
  EXPECT_THROW(IntervalResponse(w, z, M, c, 0.0), std::invalid_argument);
  EXPECT_THROW(IntervalResponse(Eigen::VectorXd::Constant(1, -1.0), z, M, c, kH), std::invalid_argument);
}
