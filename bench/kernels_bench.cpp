// Speed of the per-number kernels of the stream (not a test): shortest round-trip text
// of the CSV's numbers, writeShortest against std::to_chars; strut forces in a batch
// (the time history's sample path) against one at a time (its right-hand side), and
// the vector pow and tanh against libm's.
#include <benchmark/benchmark.h>

#include <charconv>
#include <cmath>
#include <random>
#include <vector>

#include "taxidyn/common/shortest.hpp"
#include "taxidyn/common/vecmath.hpp"
#include "taxidyn/gear/gear.hpp"

namespace {

constexpr int kNumbers = 65000;

// CPU time per item of each iteration's `n`, printed as a time ("26.8ns").
benchmark::Counter perItem(int n) {
  return benchmark::Counter(static_cast<double>(n),
                            benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}  // the reference run's CSV: 5001 rows of 13 numbers

// Like the CSV's: log-uniform magnitudes 1e-3 … 1e7, 30 % negative, full precision.
std::vector<double> csvLikeValues() {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> mag(-3.0, 7.0), u(0.0, 1.0);
  std::vector<double> v(kNumbers);
  for (double& x : v) x = std::pow(10.0, mag(rng)) * (u(rng) < 0.3 ? -1.0 : 1.0);
  return v;
}

void BM_Format_to_chars(benchmark::State& state) {
  const std::vector<double> v = csvLikeValues();
  std::vector<char> buf(kNumbers * 26);
  for (auto _ : state) {
    char* p = buf.data();
    for (double x : v) {
      p = std::to_chars(p, p + 32, x).ptr;
      *p++ = ',';
    }
    benchmark::DoNotOptimize(p);
  }
  state.counters["per_number"] = perItem(kNumbers);
}
BENCHMARK(BM_Format_to_chars);

void BM_Format_writeShortest(benchmark::State& state) {
  const std::vector<double> v = csvLikeValues();
  std::vector<char> buf(kNumbers * 26);
  for (auto _ : state) {
    char* p = buf.data();
    for (double x : v) {
      p = taxidyn::writeShortest(p, x);
      *p++ = ',';
    }
    benchmark::DoNotOptimize(p);
  }
  state.counters["per_number"] = perItem(kNumbers);
}
BENCHMARK(BM_Format_writeShortest);

taxidyn::gear::GearParams referenceNose() {
  taxidyn::gear::GearParams g;
  g.piston_area = 10;
  g.air_volume = 120;
  g.air_pressure = 630;
  g.polytropic = 1.1;
  g.stroke_max = 10;
  g.orifice_compression = 0.8;
  g.orifice_extension = 3.2;
  g.friction = 300;
  g.friction_speed = 1.0;
  g.stop_stiffness = 1.0e6;
  return g;
}

// Strut force totals of 64 states of two gears: arg 0 one state at a time (the
// right-hand side's pattern), arg 1 all in one batch (the sample path's).
void BM_StrutForces(benchmark::State& state) {
  const taxidyn::gear::GearParams gears[2] = {referenceNose(), referenceNose()};
  constexpr int n = 64;
  std::vector<double> s(n), sd(n), f(n);
  for (int i = 0; i < n; ++i) {
    s[i] = 9.0 * std::fmod(i * 0.618, 1.0);
    sd[i] = 4.0 * (std::fmod(i * 0.755, 1.0) - 0.5);
  }
  const bool batch = state.range(0) == 1;
  for (auto _ : state) {
    if (batch) {
      taxidyn::gear::strutForceTotals(gears, 2, s.data(), sd.data(), f.data(), n);
    } else {
      for (int i = 0; i < n; ++i) f[i] = taxidyn::gear::strutForce(gears[i % 2], s[i], sd[i]).total();
    }
    benchmark::DoNotOptimize(f.data());
    benchmark::ClobberMemory();
  }
  state.counters["per_state"] = perItem(n);
}
BENCHMARK(BM_StrutForces)->Arg(0)->Arg(1);

// pow over 64 air-spring ratios: libm one by one, taxidyn::vm in one batch.
void BM_Pow(benchmark::State& state) {
  constexpr int n = 64;
  std::vector<double> x(n), y(n, 1.1), out(n);
  for (int i = 0; i < n; ++i) x[i] = 1.0 + 5.0 * std::fmod(i * 0.618, 1.0);
  const bool vec = state.range(0) == 1;
  for (auto _ : state) {
    if (vec) {
      taxidyn::vm::pow(x.data(), y.data(), out.data(), n);
    } else {
      for (int i = 0; i < n; ++i) out[i] = std::pow(x[i], y[i]);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["per_value"] = perItem(n);
}
BENCHMARK(BM_Pow)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
