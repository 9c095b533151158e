// The exact mode recurrence and the windowed synthesis: closed forms, backends,
// window invariance, checkpoints.
#include <gtest/gtest.h>

#include <cmath>
#include <new>
#include <random>

#include "support/alloc_counts.hpp"  // the counting operator new: support/alloc_counter.cpp
#include "taxidyn/synth/synth.hpp"

using namespace taxidyn;
using synth::Backend;

namespace {

// Exact response of M q̈ + 2ζωM q̇ + ω²M q = a + b·τ over one interval of length h,
// from (q0, v0), by the particular + homogeneous solution (independent of expm),
// in long double: the particular solution cancels digits at low ω.
using LVec = Eigen::Matrix<long double, 2, 1>;
LVec closedFormStep(long double w, long double z, long double M, long double h, long double a,
                    long double b, LVec x) {
  if (w == 0.0L) {  // rigid: integrate the linear force twice
    return {x(0) + x(1) * h + (a * h * h / 2 + b * h * h * h / 6) / M, x(1) + (a * h + b * h * h / 2) / M};
  }
  const long double wd = w * std::sqrt(1 - z * z);
  const long double qp0 = a / (M * w * w) - 2 * z * b / (M * w * w * w);
  const long double vp = b / (M * w * w);
  const long double c1 = x(0) - qp0, c2 = (x(1) - vp + z * w * c1) / wd;
  const long double e = std::exp(-z * w * h), cs = std::cos(wd * h), sn = std::sin(wd * h);
  const long double qh = e * (c1 * cs + c2 * sn);
  const long double vh = e * (-z * w * (c1 * cs + c2 * sn) + wd * (-c1 * sn + c2 * cs));
  return {qp0 + b * h / (M * w * w) + qh, vp + vh};
}

double maxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// One-mode recurrence against the closed form over a force sequence.
double recurrenceError(double w, double z, double M, double h, const std::vector<double>& f) {
  const synth::ModeRecurrence r = synth::discretize(w, z, M, h);
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  LVec y = LVec::Zero();
  std::vector<double> err, ref;
  for (size_t n = 0; n + 1 < f.size(); ++n) {
    x = r.a * x + r.b0 * f[n] + r.b1 * f[n + 1];
    y = closedFormStep(w, z, M, h, f[n], ((long double)f[n + 1] - f[n]) / h, y);
    err.push_back(std::abs(x(0) - (double)y(0)));
    ref.push_back((double)y(0));
  }
  return maxAbs(err) / maxAbs(ref);
}

std::vector<double> forceSequence(const std::string& kind, int n) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  std::vector<double> f(n);
  for (int i = 0; i < n; ++i) {
    if (kind == "ramp") f[i] = 10.0 * i;
    if (kind == "step") f[i] = i < 5 ? 0.0 : 1000.0;
    if (kind == "random") f[i] = 1000.0 * g(rng);
  }
  return f;
}

synth::SynthParams testModes(Backend b, int window) {
  synth::SynthParams p;
  const int m = 9;
  p.omega.resize(m);
  // From very slow to far above the sampling rate (ω·dt from 1e-4 to 500).
  p.omega << 0.4, 2.4, 40, 180, 900, 4000, 2e4, 2e5, 2e6;
  p.zeta = Eigen::VectorXd::Constant(m, 0.02);
  p.gen_mass = Eigen::VectorXd::Constant(m, 1.0);
  p.gen_mass(0) = 143.0;
  p.participation.resize(m, 2);
  for (int j = 0; j < m; ++j) p.participation.row(j) << std::cos(j + 1.0), std::sin(2.0 * j + 0.5);
  p.dt = 0.00025;
  p.window = window;
  p.backend = b;
  return p;
}

// Runs the synthesis over `n` samples of random forces; returns the q, q̇, q̈ table.
stream::RowMatrix synthesize(const synth::SynthParams& p, int n) {
  synth::Synth s(p);
  synth::SynthState st = s.initialState();
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  stream::RowMatrix all(n, 3 * s.modes());
  stream::Chunk u(p.window, s.inputs(), p.dt), out(p.window, 3 * s.modes(), p.dt);
  std::vector<double> forces(static_cast<size_t>(n) * s.inputs());
  for (auto& v : forces) v = 1e4 * g(rng);
  for (int k = 0; k < s.inputs(); ++k) forces[k] = 0.0;  // from rest
  while (st.step < n) {
    const int rows = static_cast<int>(std::min<long>(p.window, n - st.step));
    u.rows = rows;
    for (int i = 0; i < rows; ++i) {
      for (int k = 0; k < s.inputs(); ++k) u.data(i, k) = forces[(st.step + i) * s.inputs() + k];
    }
    const long first = st.step;
    s.process(st, u, out);
    all.middleRows(first, rows) = out.data.topRows(rows);
  }
  return all;
}

// Largest difference of any column relative to its range; an acceleration column is
// measured against the larger of its range and its elastic term ω²·range(q) (for a
// quasi-static mode q̈ is the small difference of large terms).
double maxRelColumnDiff(const stream::RowMatrix& a, const stream::RowMatrix& b,
                        const Eigen::VectorXd& omega) {
  const int m = static_cast<int>(omega.size());
  auto range = [&](int c) { return a.col(c).maxCoeff() - a.col(c).minCoeff(); };
  double worst = 0;
  for (int c = 0; c < a.cols(); ++c) {
    double scale = range(c);
    if (c >= 2 * m) scale = std::max(scale, omega(c - 2 * m) * omega(c - 2 * m) * range(c - 2 * m));
    worst = std::max(worst, (a.col(c) - b.col(c)).cwiseAbs().maxCoeff() / scale);
  }
  return worst;
}

}  // namespace

TEST(ModeRecurrence, MatchesClosedFormForPiecewiseLinearForces) {
  for (const char* kind : {"ramp", "step", "random"}) {
    const std::vector<double> f = forceSequence(kind, 4000);
    EXPECT_LT(recurrenceError(2 * M_PI * 0.3855, 0.02, 1.0, 0.00025, f), 1e-11) << kind;
    EXPECT_LT(recurrenceError(2 * M_PI * 29.28, 0.02, 1.0, 0.00025, f), 1e-11) << kind;
    EXPECT_LT(recurrenceError(2 * M_PI * 148.6, 0.02, 1.0, 0.002, f), 1e-11) << kind;
  }
}

TEST(ModeRecurrence, RigidModeMatchesDoubleIntegration) {
  for (const char* kind : {"ramp", "step", "random"}) {
    EXPECT_LT(recurrenceError(0.0, 0.0, 143.2, 0.00025, forceSequence(kind, 4000)), 1e-13) << kind;
  }
}

TEST(ModeRecurrence, KeepsFullAccuracyAtTinyOmegaDt) {
  // ω·h = 1e-5: compare with the Taylor series of the same exponential in long double.
  const double w = 0.04, z = 0.02, M = 1.0, h = 0.00025;
  const synth::ModeRecurrence r = synth::discretize(w, z, M, h);
  long double S[4][4] = {{0, 1, 0, 0}, {-(long double)w * w, -2.0L * z * w, 1.0L / M, 0}, {0, 0, 0, 1}, {0, 0, 0, 0}};
  long double E[4][4] = {}, T[4][4] = {};
  for (int i = 0; i < 4; ++i) E[i][i] = T[i][i] = 1;
  for (int k = 1; k < 30; ++k) {
    long double N[4][4] = {};
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int l = 0; l < 4; ++l) N[i][j] += T[i][l] * S[l][j] * h / k;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) E[i][j] += (T[i][j] = N[i][j]);
  }
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(r.a(i, j), (double)E[i][j], 1e-16 * std::max(1.0, std::abs((double)E[i][j])));
    const double b1 = (double)(E[i][3] / h), b0 = (double)(E[i][2] - E[i][3] / h);
    EXPECT_NEAR(r.b1(i), b1, 1e-14 * std::abs(b1)) << i;
    EXPECT_NEAR(r.b0(i), b0, 1e-14 * std::abs(b0)) << i;
  }
}

TEST(Synth, FftAgreesWithRecurrence) {
  for (int window : {16, 256}) {
    const auto a = synthesize(testModes(Backend::Recurrence, window), 3000);
    const auto b = synthesize(testModes(Backend::Fft, window), 3000);
    EXPECT_LT(maxRelColumnDiff(a, b, testModes(Backend::Fft, 16).omega), 1e-12) << "window " << window;
  }
}

TEST(Synth, WindowLengthDoesNotChangeOutput) {
  for (Backend be : {Backend::Recurrence, Backend::Fft, Backend::Split}) {
    const auto whole = synthesize(testModes(be, 5000), 5000);
    for (int window : {16, 1000, 4096}) {
      EXPECT_LT(maxRelColumnDiff(whole, synthesize(testModes(be, window), 5000), testModes(be, 16).omega), 1e-12)
          << synth::backendName(be) << " window " << window;
    }
  }
}

TEST(Synth, ContinuingFromACopiedStateIsBitIdentical) {
  for (Backend be : {Backend::Recurrence, Backend::Fft, Backend::Split}) {
    const synth::SynthParams p = testModes(be, 64);
    synth::Synth s(p);
    synth::SynthState st = s.initialState();
    stream::Chunk u(64, 2, p.dt), out(64, 3 * s.modes(), p.dt);
    u.rows = 64;
    u.data.setRandom();
    for (int w = 0; w < 3; ++w) s.process(st, u, out);
    synth::SynthState copy = st;
    stream::Chunk o1 = out, o2 = out;
    s.process(st, u, o1);
    s.process(copy, u, o2);
    EXPECT_EQ(o1.data, o2.data) << synth::backendName(be);
    EXPECT_EQ(st.step, copy.step);
  }
}

// Drives s over n samples of random inputs (from rest, seed `seed`), window by window;
// returns its modal outputs (q, q̇, q̈ of the modes it carries) and, with fast modes,
// its outputs (`outputs` columns).
struct OutputsRun {
  stream::RowMatrix modal, outputs;
};
OutputsRun synthesizeWithOutputs(synth::Synth& s, const synth::SynthParams& p, int n, int outputs, unsigned seed) {
  OutputsRun r;
  synth::SynthState st = s.initialState();
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  r.modal.setZero(n, 3 * s.outputModes());
  r.outputs.setZero(n, outputs);
  stream::Chunk u(p.window, s.inputs(), p.dt), out(p.window, 3 * s.modes(), p.dt), y(p.window, outputs, p.dt);
  while (st.step < n) {
    const int rows = static_cast<int>(std::min<long>(p.window, n - st.step));
    u.rows = rows;
    for (int i = 0; i < rows; ++i) {
      for (int k = 0; k < s.inputs(); ++k) u.data(i, k) = st.step + i == 0 ? 0.0 : 1e4 * g(rng);
    }
    const long first = st.step;
    s.process(st, u, out, &y);
    r.modal.middleRows(first, rows) = out.data.topRows(rows).leftCols(3 * s.outputModes());
    if (!s.fastModes().empty()) r.outputs.middleRows(first, rows) = y.data.topRows(rows);
  }
  return r;
}

TEST(Synth, SplitIsTheRecurrenceForSlowModesAndTheFftPathForFastOnes) {
  // With outputs, the FFT and split backends sum the modes that die out within a window
  // into transfer functions; the split backend steps the others by the recurrence. So
  // its slow modes' columns are the recurrence backend's bit for bit, its outputs the
  // FFT backend's bit for bit, and slow plus fast parts equal the recurrence's response
  // mapped to the outputs to round-off (1e-12 of each output's range).
  const int window = 256, n = 3000;
  auto withOutputs = [&](Backend be) {
    synth::SynthParams p = testModes(be, window);
    const int m = static_cast<int>(p.omega.size());
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> c(-1.0, 1.0);
    p.out_q.resize(3, m);
    p.out_v.resize(3, m);
    p.out_a.resize(3, m);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < m; ++j) {
        // Scaled so that every mode's share of an output is of a size.
        const double w2 = p.omega(j) * p.omega(j);
        p.out_q(i, j) = c(rng) * w2;
        p.out_v(i, j) = c(rng) * p.omega(j);
        p.out_a(i, j) = c(rng);
      }
    }
    return p;
  };
  struct Run {
    stream::RowMatrix modal, outputs;
    std::vector<int> fast;
    std::vector<int> column;
  };
  auto run = [&](const synth::SynthParams& p) {
    synth::Synth s(p);
    Run r;
    r.fast = s.fastModes();
    for (int j = 0; j < s.modes(); ++j) r.column.push_back(s.column(j));
    OutputsRun o = synthesizeWithOutputs(s, p, n, 3, 11);
    r.modal = std::move(o.modal);
    r.outputs = std::move(o.outputs);
    return r;
  };
  const synth::SynthParams ps = withOutputs(Backend::Split);
  const Run split = run(ps), fft = run(withOutputs(Backend::Fft)), rec = run(withOutputs(Backend::Recurrence));
  const int m = static_cast<int>(ps.omega.size());
  ASSERT_EQ(split.fast, fft.fast);
  ASSERT_EQ(split.fast, (std::vector<int>{7, 8}));  // ω = 2e5, 2e6: |λ|^256 ≤ 1e-18
  EXPECT_TRUE(rec.fast.empty());
  const int ms = m - static_cast<int>(split.fast.size());
  EXPECT_EQ(split.outputs, fft.outputs);
  for (int j = 0; j < m; ++j) {
    const int c = split.column[j];
    if (c < 0) continue;
    for (int part = 0; part < 3; ++part) {
      EXPECT_EQ(split.modal.col(part * ms + c), rec.modal.col(part * m + j)) << "mode " << j << " part " << part;
    }
  }
  // The whole outputs: slow modes mapped plus the transfer functions' part, against
  // every mode of the recurrence mapped.
  for (int i = 0; i < 3; ++i) {
    Eigen::VectorXd all = Eigen::VectorXd::Zero(n), parts = split.outputs.col(i);
    for (int j = 0; j < m; ++j) {
      all += ps.out_q(i, j) * rec.modal.col(j) + ps.out_v(i, j) * rec.modal.col(m + j) +
             ps.out_a(i, j) * rec.modal.col(2 * m + j);
      const int c = split.column[j];
      if (c >= 0)
        parts += ps.out_q(i, j) * split.modal.col(c) + ps.out_v(i, j) * split.modal.col(ms + c) +
                 ps.out_a(i, j) * split.modal.col(2 * ms + c);
    }
    const double range = all.maxCoeff() - all.minCoeff();
    EXPECT_LT((all - parts).cwiseAbs().maxCoeff(), 1e-12 * range) << "output " << i;
  }
}

TEST(Synth, SplitWithEveryModeFastIsTheFftPath) {
  // Only modes that die out within the window (ω = 2e5, 2e6 at 256 samples): the split
  // path has nothing to step, and its outputs are the FFT path's bit for bit.
  const int window = 256, n = 1000;
  auto params = [&](Backend be) {
    synth::SynthParams p = testModes(be, window);
    const std::vector<int> keep{7, 8};
    p.omega = p.omega(keep).eval();
    p.zeta = p.zeta(keep).eval();
    p.gen_mass = p.gen_mass(keep).eval();
    p.participation = p.participation(keep, Eigen::all).eval();
    p.out_q = Eigen::MatrixXd::Ones(2, 2);
    p.out_v = Eigen::MatrixXd::Constant(2, 2, 1e-3);
    p.out_a = Eigen::MatrixXd::Constant(2, 2, 1e-6);
    return p;
  };
  auto run = [&](Backend be) {
    const synth::SynthParams p = params(be);
    synth::Synth s(p);
    EXPECT_EQ(s.outputModes(), 0) << synth::backendName(be);
    return synthesizeWithOutputs(s, p, n, 2, 3).outputs;
  };
  const stream::RowMatrix split = run(Backend::Split), fft = run(Backend::Fft);
  EXPECT_EQ(split, fft);
  EXPECT_GT(split.cwiseAbs().maxCoeff(), 0.0);
}

TEST(Synth, AnAllocationFailingAnywhereInTheConstructorLeavesTheNextRunTheSame) {
  // The FFT and split constructors allocate FFTW's buffers and plans between the
  // standard containers' allocations. Each of those operator new calls in turn throws
  // std::bad_alloc: the constructor passes it on, and what it had made is freed (the
  // sanitizer build's leak check fails the test otherwise). A construction after all
  // of them synthesizes bit for bit what the first one did.
  const int window = 64, n = 300;
  for (Backend be : {Backend::Fft, Backend::Split}) {
    synth::SynthParams p = testModes(be, window);
    const int m = static_cast<int>(p.omega.size());
    p.out_q = Eigen::MatrixXd::Ones(2, m);
    p.out_v = Eigen::MatrixXd::Constant(2, m, 1e-3);
    p.out_a = Eigen::MatrixXd::Constant(2, m, 1e-6);
    OutputsRun a;
    long news = 0;
    {
      taxidyn::testing::g_news = 0;
      taxidyn::testing::g_count = true;
      synth::Synth first(p);
      taxidyn::testing::g_count = false;
      news = taxidyn::testing::g_news.load();
      ASSERT_FALSE(first.fastModes().empty()) << synth::backendName(be);
      a = synthesizeWithOutputs(first, p, n, 2, 9);
    }
    ASSERT_GT(news, 5) << synth::backendName(be);
    for (long k = 1; k <= news; ++k) {
      taxidyn::testing::g_fail_in = k;
      EXPECT_THROW(synth::Synth s(p), std::bad_alloc) << synth::backendName(be) << ": allocation " << k << " of " << news;
      taxidyn::testing::g_fail_in = 0;
    }
    synth::Synth again(p);
    const OutputsRun b = synthesizeWithOutputs(again, p, n, 2, 9);
    EXPECT_EQ(a.modal, b.modal) << synth::backendName(be);
    EXPECT_EQ(a.outputs, b.outputs) << synth::backendName(be);
    EXPECT_GT(a.outputs.cwiseAbs().maxCoeff(), 0.0);
  }
}
