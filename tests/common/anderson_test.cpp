// Anderson acceleration (taxidyn::Anderson): on a linear contraction its fixed point is
// the solution of (I − A)x = b, reached in at most n + 1 steps when every difference
// is kept (it is GMRES then) and far sooner than the plain iteration with a few; on a
// nonlinear map, the map's fixed point; the weights are the norm of the least squares,
// not the answer; refused inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

#include "taxidyn/common/anderson.hpp"

using taxidyn::Anderson;

namespace {

// A = Q·diag(λ)·Qᵀ with λ evenly in [lo, hi] (symmetric), b random.
struct Linear {
  Eigen::MatrixXd a;
  Eigen::VectorXd b, fixed;
  Linear(int n, double lo, double hi, unsigned seed) {
    std::mt19937 gen(seed);
    std::normal_distribution<double> nd;
    Eigen::MatrixXd m(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) m(i, j) = nd(gen);
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(m);
    const Eigen::MatrixXd q = qr.householderQ();
    Eigen::VectorXd lam(n);
    for (int i = 0; i < n; ++i) lam(i) = n == 1 ? hi : lo + (hi - lo) * i / (n - 1);
    a = q * lam.asDiagonal() * q.transpose();
    b.resize(n);
    for (int i = 0; i < n; ++i) b(i) = nd(gen);
    fixed = (Eigen::MatrixXd::Identity(n, n) - a).lu().solve(b);
  }
};

// Steps until ‖G(x) − x‖∞ ≤ tol (at most `most`); x ends as the last input.
template <class G>
int iterate(Anderson* acc, G&& g, Eigen::VectorXd& x, double tol, int most) {
  const int n = static_cast<int>(x.size());
  Eigen::VectorXd gx(n);
  for (int k = 1; k <= most; ++k) {
    g(x, gx);
    if ((gx - x).lpNorm<Eigen::Infinity>() <= tol) {
      x = gx;
      return k;
    }
    if (acc) {
      acc->step(x.data(), gx.data(), x.data());
    } else {
      x = gx;
    }
  }
  return most + 1;
}

// The plain iteration and Anderson(depth) from x = 0 to the residual tol: their counts
// of evaluations and last inputs.
struct Both {
  int plain, anderson;
  Eigen::VectorXd x_plain, x_anderson;
};
template <class G>
Both plainAndAnderson(int n, int depth, G&& g, double tol, int most) {
  Both r{0, 0, Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n)};
  r.plain = iterate(nullptr, g, r.x_plain, tol, most);
  Anderson acc(n, depth);
  const std::vector<double> w(n, 1.0);
  acc.reset(n, w.data());
  r.anderson = iterate(&acc, g, r.x_anderson, tol, most);
  return r;
}

}  // namespace

TEST(Anderson, KeepingEveryDifferenceItSolvesALinearFixedPointInNPlusOneSteps) {
  const int n = 6;
  const Linear p(n, -0.9, 0.9, 1);
  Anderson acc(n, n + 2);
  const std::vector<double> w(n, 1.0);
  acc.reset(n, w.data());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  const int k = iterate(&acc, [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) { out = p.a * v + p.b; }, x, 1e-11,
                        50);
  const double err = (x - p.fixed).lpNorm<Eigen::Infinity>() / p.fixed.lpNorm<Eigen::Infinity>();
  std::printf("n = %d, every difference kept: %d evaluations, %.3e from (I − A)⁻¹b\n", n, k, err);
  // n + 1 Anderson steps reach the solution in exact arithmetic; the next evaluation sees it.
  EXPECT_LE(k, n + 3);
  EXPECT_LT(err, 1e-10);
}

TEST(Anderson, WithAFewDifferencesItNeedsFarFewerStepsThanThePlainIteration) {
  // Eigenvalues 0 … 0.95 (a coupling that feeds back with one sign, as the iterative
  // hybrid's mostly does): the plain iteration gains a factor 0.95 a step.
  const int n = 200;
  const Linear p(n, 0.0, 0.95, 2);
  const Both r = plainAndAnderson(n, 5, [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) { out = p.a * v + p.b; },
                                  1e-9, 5000);
  const int plain = r.plain, anderson = r.anderson;
  const Eigen::VectorXd &x0 = r.x_plain, &x1 = r.x_anderson;
  const double scale = p.fixed.lpNorm<Eigen::Infinity>();
  const double e0 = (x0 - p.fixed).lpNorm<Eigen::Infinity>() / scale, e1 = (x1 - p.fixed).lpNorm<Eigen::Infinity>() / scale;
  std::printf("eigenvalues 0 … 0.95, n = %d: plain %d evaluations (%.2e), Anderson(5) %d (%.2e)\n", n, plain, e0, anderson, e1);
  EXPECT_LE(plain, 5000);
  EXPECT_LT(anderson * 3, plain);
  EXPECT_LT(e1, 1e-7);  // the residual 1e-9 times ‖(I − A)⁻¹‖ = 20, with margin
}

TEST(Anderson, OnANonlinearContractionItFindsItsFixedPoint) {
  // x_i = 0.5·cos(x_{i+1}) + 0.3·tanh(x_{i−1}) + c_i (cyclic): a contraction (Lipschitz ≤ 0.8).
  const int n = 40;
  Eigen::VectorXd c(n);
  for (int i = 0; i < n; ++i) c(i) = std::sin(0.7 * i);
  auto g = [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) {
    for (int i = 0; i < n; ++i) out(i) = 0.5 * std::cos(v((i + 1) % n)) + 0.3 * std::tanh(v((i + n - 1) % n)) + c(i);
  };
  const Both r = plainAndAnderson(n, 4, g, 1e-13, 1000);
  const int plain = r.plain, anderson = r.anderson;
  const Eigen::VectorXd &x0 = r.x_plain, &x1 = r.x_anderson;
  Eigen::VectorXd gx(n);
  g(x1, gx);
  std::printf("nonlinear: plain %d evaluations, Anderson(4) %d; residual %.2e, %.2e from the plain answer\n", plain,
              anderson, (gx - x1).lpNorm<Eigen::Infinity>(), (x1 - x0).lpNorm<Eigen::Infinity>());
  EXPECT_LT(anderson, plain);
  EXPECT_LT((x1 - x0).lpNorm<Eigen::Infinity>(), 1e-11);  // both within 1e-13/(1 − 0.8) of the fixed point
}

TEST(Anderson, TheWeightsChangeThePathNotTheAnswer) {
  const int n = 30;
  const Linear p(n, -0.9, 0.9, 3);
  auto g = [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) { out = p.a * v + p.b; };
  std::vector<double> w(n);
  for (int i = 0; i < n; ++i) w[i] = std::pow(10.0, (i % 5) - 2.0);
  Anderson acc(n, 5);
  acc.reset(n, w.data());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  const int k = iterate(&acc, g, x, 1e-11, 2000);
  EXPECT_LE(k, 2000);
  EXPECT_LT((x - p.fixed).lpNorm<Eigen::Infinity>(), 1e-9 * p.fixed.lpNorm<Eigen::Infinity>());
  // A smaller problem after reset: the history of the larger one plays no part.
  const Linear s(8, -0.5, 0.5, 4);
  acc.reset(8, w.data());
  Eigen::VectorXd y = Eigen::VectorXd::Zero(8);
  iterate(&acc, [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) { out = s.a * v + s.b; }, y, 1e-12, 100);
  EXPECT_LT((y - s.fixed).lpNorm<Eigen::Infinity>(), 1e-10 * s.fixed.lpNorm<Eigen::Infinity>());
}

TEST(Anderson, RefusesWhatItCannotDo) {
  EXPECT_THROW(Anderson(0, 3), std::invalid_argument);
  EXPECT_THROW(Anderson(4, 0), std::invalid_argument);
  Anderson acc(4, 2);
  const double ok[5] = {1, 1, 1, 1, 1}, zero[4] = {1, 0, 1, 1}, nan[4] = {1, NAN, 1, 1};
  EXPECT_THROW(acc.reset(5, ok), std::invalid_argument);
  EXPECT_THROW(acc.reset(0, ok), std::invalid_argument);
  EXPECT_THROW(acc.reset(4, zero), std::invalid_argument);
  EXPECT_THROW(acc.reset(4, nan), std::invalid_argument);
  EXPECT_NO_THROW(acc.reset(4, ok));
}
