// Speed and memory of the synthesis and of whole runs (Google Benchmark). Not a test:
// it checks nothing, it reports figures.
//
//   BM_Run/<method>                       a whole 10 s run of configs/reference-beam-am2.toml
//                                         (no sinks, no summary), model built outside
//   BM_Synth/<backend>/modes:M/window:L   Synth::process, one window of random forces
//                                         of 2 inputs per iteration, state carried;
//                                         items = rows·modes (mode-samples)
//   BM_SynthChannels/<backend>_6ch/...    the same plus the map to 6 load channels,
//                                         as the hybrid runs it (FFT, split: fast
//                                         modes in transfer functions)
//
// Counters: ns_per_mode_sample (thread CPU time per mode-sample), mem_MB (heap the
// synthesis and its output chunk hold after their first window: FFTW plans and
// spectra, modal forces, q/q̇/q̈ columns), fast_modes (modes in the FFT backend's
// transfer functions), sim_s_per_cpu_s (simulated seconds per
// CPU second), first_run_ms (CPU time of the process's first run, planning included).
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "taxidyn/config/config.hpp"
#include "taxidyn/run/simulation.hpp"
#include "taxidyn/structure/beam.hpp"
#include "taxidyn/structure/modal_model.hpp"
#include "taxidyn/synth/synth.hpp"

namespace {

using taxidyn::synth::Backend;

constexpr double kDt = 0.00025;      // sample step [s]
constexpr double kZeta = 0.02;       // modal damping [-]
constexpr double kGearX[2] = {100.0, 800.0};  // reference gear positions [in]
constexpr double kForceRms = 1.0e4;  // random input force increments [lbf]

// Thread CPU time [s] (what Google Benchmark reports by default).
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Bytes in use on the heap (glibc: arena blocks plus mmapped blocks).
double heapBytes() {
  const struct mallinfo2 mi = mallinfo2();
  return static_cast<double>(mi.uordblks + mi.hblkhd);
}

// Elements of the reference beam that give at least m flexible modes.
int elementsFor(int m) {
  if (m <= 24) return 12;   // 26 modes
  if (m <= 100) return 50;  // 102 modes
  return 600;               // 1202 modes
}

// All modes of the reference beam with `elements` elements, built once per size.
const taxidyn::structure::ModalModel& beamModes(int elements) {
  static std::map<int, std::unique_ptr<taxidyn::structure::ModalModel>> cache;
  auto& slot = cache[elements];
  if (!slot) {
    taxidyn::structure::BeamParams bp;
    bp.elements = elements;
    bp.damping = kZeta;
    const taxidyn::structure::StickModel stick(taxidyn::structure::beamStick(bp));
    taxidyn::structure::ModelRequest req;
    for (double x : kGearX) req.gear_nodes.push_back(static_cast<int>(std::lround(x / (bp.length / elements))));
    slot = std::make_unique<taxidyn::structure::ModalModel>(
        taxidyn::structure::buildModalModel(stick, taxidyn::structure::solveModes(stick), req));
  }
  return *slot;
}

// The first m flexible modes of the beam (mode indices 2 … m+1), driven at the two
// reference gear nodes.
taxidyn::synth::SynthParams synthParams(int m, int window, Backend backend) {
  const auto& modes = beamModes(elementsFor(m));
  taxidyn::synth::SynthParams p;
  p.omega = modes.omega.segment(2, m);
  p.zeta = Eigen::VectorXd::Constant(m, kZeta);
  p.gen_mass = modes.gen_mass.segment(2, m);
  p.participation.resize(m, 2);
  for (int g = 0; g < 2; ++g) p.participation.col(g) = modes.gear_rows.row(g).segment(2, m).transpose();
  p.dt = kDt;
  p.window = window;
  p.backend = backend;
  return p;
}

// A whole run of the reference config with `overrides`; items = integration steps.
void BM_Run(benchmark::State& state, std::vector<std::string> overrides) {
  const std::string cfg_path = std::string(TAXIDYN_SOURCE_DIR) + "/configs/reference-beam-am2.toml";
  overrides.push_back("motion.duration=10.0");
  const auto cfg = taxidyn::config::loadConfig(cfg_path, overrides);
  const taxidyn::run::Model model = taxidyn::run::buildModel(cfg);

  // The first run of this config in the process, once (Google Benchmark calls this
  // function several times): FFTW plans its sizes then and later Synths
  // of the same size reuse the plans. The runs are registered first, so this is cold.
  static std::map<std::string, double> first_cpu;
  std::string key;
  for (const auto& o : overrides) key += o + ";";
  if (!first_cpu.count(key)) {
    const double t0 = threadCpuSeconds();
    taxidyn::run::Simulation sim(model);
    benchmark::DoNotOptimize(sim.run({}, nullptr));
    first_cpu[key] = threadCpuSeconds() - t0;
  }

  long steps = 0, rhs = 0, accepted = 0;
  const double cpu0 = threadCpuSeconds();
  for (auto _ : state) {
    taxidyn::run::Simulation sim(model);
    const taxidyn::run::RunStats rs = sim.run({}, nullptr);
    steps += rs.steps;
    rhs += rs.rhs_evaluations;
    accepted += rs.accepted_steps;
    benchmark::DoNotOptimize(rs);
  }
  const double cpu = threadCpuSeconds() - cpu0;

  state.SetItemsProcessed(steps);
  state.counters["sim_s_per_cpu_s"] =
      cfg.motion.duration * static_cast<double>(state.iterations()) / cpu;
  // The time history's throughput: output-grid samples, integrator steps (RK4: one a
  // sample; adaptive: the accepted ones) and right-hand-side evaluations per CPU second.
  state.counters["samples_per_cpu_s"] = static_cast<double>(steps) / cpu;
  state.counters["th_steps_per_cpu_s"] = static_cast<double>(accepted > 0 ? accepted : steps) / cpu;
  state.counters["rhs_per_cpu_s"] = static_cast<double>(rhs) / cpu;
  state.counters["first_run_ms"] = 1e3 * first_cpu[key];
}

// Hybrid default: 8-mode time history, 14-mode synthesis (auto backend).
BENCHMARK_CAPTURE(BM_Run, hybrid_8_14, std::vector<std::string>{})->Unit(benchmark::kMillisecond);
// The same with the FFT backend forced.
BENCHMARK_CAPTURE(BM_Run, hybrid_8_14_fft, std::vector<std::string>{"analysis.synth=fft"})
    ->Unit(benchmark::kMillisecond);
// Direct time history with 14 modes.
BENCHMARK_CAPTURE(BM_Run, time_history_14,
                  std::vector<std::string>{"analysis.method=time-history", "analysis.th_modes=14"})
    ->Unit(benchmark::kMillisecond);
// The time history's throughput by modes and integrator (direct method: the loads are
// recovered from its modes, no synthesis).
BENCHMARK_CAPTURE(BM_Run, time_history_8,
                  std::vector<std::string>{"analysis.method=time-history", "analysis.th_modes=8"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, time_history_8_rk4,
                  std::vector<std::string>{"analysis.method=time-history", "analysis.th_modes=8",
                                           "analysis.integrator=rk4"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Run, time_history_14_rk4,
                  std::vector<std::string>{"analysis.method=time-history", "analysis.th_modes=14",
                                           "analysis.integrator=rk4"})
    ->Unit(benchmark::kMillisecond);

void BM_Synth(benchmark::State& state, Backend backend) {
  const int m = static_cast<int>(state.range(0));
  const int window = static_cast<int>(state.range(1));
  auto params = synthParams(m, window, backend);  // the modes are built outside the heap delta

  // Random forces of one window, the same every iteration.
  taxidyn::stream::Chunk u(window, 2, kDt);
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> force(0.0, kForceRms);
  for (int i = 0; i < window; ++i) {
    for (int g = 0; g < 2; ++g) u.data(i, g) = force(rng);
  }
  u.rows = window;

  // The synthesis, its output chunk and one warm-up window: their heap is mem_MB.
  const double heap0 = heapBytes();
  taxidyn::synth::Synth synth(std::move(params));
  taxidyn::stream::Chunk out(window, 3 * m, kDt);
  taxidyn::synth::SynthState st = synth.initialState();
  u.first_step = st.step;
  synth.process(st, u, out);
  const double mem = heapBytes() - heap0;

  const double cpu0 = threadCpuSeconds();
  for (auto _ : state) {
    u.first_step = st.step;
    synth.process(st, u, out);
    benchmark::DoNotOptimize(out.data.data());
    benchmark::ClobberMemory();
  }
  const double cpu = threadCpuSeconds() - cpu0;

  const double items = static_cast<double>(state.iterations()) * window * m;
  state.SetItemsProcessed(static_cast<int64_t>(items));
  state.counters["ns_per_mode_sample"] = 1e9 * cpu / items;
  state.counters["mem_MB"] = mem / 1048576.0;
}

// Window lengths × mode counts, the same for both backends.
void synthArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"modes", "window"});
  for (int m : {14, 100, 1200}) {
    for (int w : {256, 1024, 4096, 16384}) b->Args({m, w});
  }
  b->Unit(benchmark::kMicrosecond);
}

BENCHMARK_CAPTURE(BM_Synth, recurrence, Backend::Recurrence)->Apply(synthArgs);
BENCHMARK_CAPTURE(BM_Synth, fft, Backend::Fft)->Apply(synthArgs);

// The same synthesis as the hybrid uses it: m modes into kChannels linear outputs
// (y = Cq·q + Cv·q̇ + Ca·q̈, like the reference's 6 md/fs channels; the values do not
// matter for speed). The recurrence writes all modes and the map takes them all; the
// FFT backend sums the modes that decay within a window into transfer functions and
// the map takes only the others. Items are still rows·modes.
constexpr int kChannels = 6;

void BM_SynthChannels(benchmark::State& state, Backend backend) {
  const int m = static_cast<int>(state.range(0));
  const int window = static_cast<int>(state.range(1));
  auto params = synthParams(m, window, backend);
  std::mt19937_64 rng(6789);
  std::uniform_real_distribution<double> coef(-1.0, 1.0);
  Eigen::MatrixXd c(kChannels, 3 * m);  // [Cq Cv Ca]
  for (int i = 0; i < c.rows(); ++i) {
    for (int j = 0; j < c.cols(); ++j) c(i, j) = coef(rng);
  }
  params.out_q = c.leftCols(m);
  params.out_v = c.middleCols(m, m);
  params.out_a = c.rightCols(m);

  taxidyn::stream::Chunk u(window, 2, kDt);
  std::normal_distribution<double> force(0.0, kForceRms);
  for (int i = 0; i < window; ++i) {
    for (int g = 0; g < 2; ++g) u.data(i, g) = force(rng);
  }
  u.rows = window;

  const double heap0 = heapBytes();
  taxidyn::synth::Synth synth(std::move(params));
  // Columns of `out` the map reads: q, q̇, q̈ of every mode not in the transfer functions.
  std::vector<char> fast(m, 0);
  for (int j : synth.fastModes()) fast[j] = 1;
  // (mode j's q at column(j) of outputModes(), its q̇ and q̈ one and two blocks on).
  std::vector<int> cols, coef_cols;  // in `out`, in c
  for (int part = 0; part < 3; ++part) {
    for (int j = 0; j < m; ++j) {
      if (fast[j]) continue;
      cols.push_back(part * synth.outputModes() + synth.column(j));
      coef_cols.push_back(part * m + j);
    }
  }
  const bool all_kept = static_cast<int>(cols.size()) == 3 * m;
  const Eigen::MatrixXd c_kept_t = c(Eigen::all, coef_cols).transpose();  // kept × channels
  taxidyn::stream::Chunk out(window, 3 * m, kDt);
  taxidyn::stream::Chunk fast_out(window, kChannels, kDt);
  taxidyn::stream::RowMatrix kept(window, all_kept ? 0 : static_cast<int>(cols.size()));
  taxidyn::stream::RowMatrix y(window, kChannels);
  taxidyn::synth::SynthState st = synth.initialState();
  // One window: synthesis, then the map of the kept modes (plus the transfer functions' part).
  auto step = [&] {
    u.first_step = st.step;
    if (all_kept) {
      synth.process(st, u, out);
      y.noalias() = out.data * c_kept_t;
    } else {
      synth.process(st, u, out, &fast_out);
      kept = out.data(Eigen::all, cols);  // gathered contiguous, as the hybrid's load-mode chunk
      y.noalias() = kept * c_kept_t;
      y += fast_out.data;
    }
  };
  step();
  const double mem = heapBytes() - heap0;

  const double cpu0 = threadCpuSeconds();
  for (auto _ : state) {
    step();
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  const double cpu = threadCpuSeconds() - cpu0;

  const double items = static_cast<double>(state.iterations()) * window * m;
  state.SetItemsProcessed(static_cast<int64_t>(items));
  state.counters["ns_per_mode_sample"] = 1e9 * cpu / items;
  state.counters["mem_MB"] = mem / 1048576.0;
  state.counters["fast_modes"] = static_cast<double>(synth.fastModes().size());
}

BENCHMARK_CAPTURE(BM_SynthChannels, recurrence_6ch, Backend::Recurrence)->Apply(synthArgs);
BENCHMARK_CAPTURE(BM_SynthChannels, fft_6ch, Backend::Fft)->Apply(synthArgs);
BENCHMARK_CAPTURE(BM_SynthChannels, split_6ch, Backend::Split)->Apply(synthArgs);

}  // namespace

BENCHMARK_MAIN();
