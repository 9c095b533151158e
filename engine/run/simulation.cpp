#include "taxidyn/run/simulation.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cctype>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>

#include "taxidyn/common/anderson.hpp"
#include "taxidyn/common/error.hpp"
#include "taxidyn/common/extrapolation.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/common/text.hpp"
#include "taxidyn/import/calculix.hpp"
#include "taxidyn/import/fe_importer.hpp"
#include "taxidyn/import/modal_file.hpp"
#include "taxidyn/import/nastran.hpp"
#include "taxidyn/run/driver.hpp"

namespace taxidyn::run {

namespace {
// The iterative hybrid's passes see the exact higher modes from the one after a change of
// at most this times the iteration tolerance on (see iterateSpan()). After a causal first
// pass a window's passes contract its change ~20 times each, so that an exact pass after
// one of 30 × the tolerance often ends it: the 8 quick moonshot cases 3.96 → 3.70 passes
// a window and 3 % less time than at 10 (20: 3.78; 50: 3.63 and the same time as 30).
constexpr double kCheapUntil = 30.0;
// ... and see them through the Hermite interpolant before, with this many exact modes or more.
constexpr int kCheapFrom = 24;
// A causal first pass whose strut forces moved from its start (the parabola through the
// last window's last three) by at most this times the tolerance makes the second pass
// exact: such a window often ends there. The 8 quick moonshot cases: at 1000×, 3.43 →
// 3.36 passes a window and ~1 % less time (on the 53 s case 19 % of the windows so quiet,
// 75 % of those ending there); since each sample's forces are made again with their own
// inputs told (TimeHistory::tellCausal), 10 000×: 2.97 → 2.81 passes, 2 % less time
// (3000×: 2.89; 30 000×: 2.75 passes, 1 % less; the second pass always exact: 2.72, 1 %).
constexpr double kQuietLead = 10000.0;
// The first pass's default tolerance against the one in use (analysis.first_pass_tolerance):
// on the moonshot's quick sweep 10× saves 5 %, 100× 6 %, 1000× 7 % of the time, the
// passes the same; 100× leaves its integration error ~1e-4 of its input's.
constexpr double kFirstPassLooser = 100.0;

double toleranceInUse(const config::AnalysisParams& a);  // below: dopri5's, by method

import::FeImportParams feParams(const config::RunConfig& cfg) {
  import::FeImportParams p;
  p.file = cfg.imported.file;
  p.gravity = cfg.stick.gravity;
  p.damping = cfg.stick.damping;
  p.max_modes = cfg.imported.modes;
  p.rigid_below = cfg.imported.rigid_below;
  p.use_mass_table = cfg.imported.use_mass_table;
  p.mass_table = cfg.imported.mass_table;
  return p;
}

// The producer of an imported structure: a neutral file, or an FE solver's files.
// `note`: how the import went, for the log once the model is known to be good.
structure::ModalModel importedModel(const config::RunConfig& cfg, std::shared_ptr<const structure::GridModel>& grids,
                                    std::string& note) {
  const config::ImportParams& ip = cfg.imported;
  if (cfg.structure_type == config::StructureType::Modal) {
    import::ModalFile f = import::readModalHeader(ip.file);
    if (f.gravity != cfg.stick.gravity)
      throw ConfigError("", "gravity", "got " + shortest(cfg.stick.gravity) + "; expected the modal model's " +
                                           shortest(f.gravity) + " (" + ip.file + " was saved with it)");
    structure::ModalModel m = import::readModalModel(f, cfg.request());
    grids = std::make_shared<structure::GridModel>(std::move(f.grids));
    return m;
  }
  std::function<void(structure::fe::ImportSink&)> read;
  if (cfg.structure_type == config::StructureType::Calculix) {
    read = [f = import::CalculixFiles{ip.file, ip.dat, ip.inp}](structure::fe::ImportSink& s) { import::readCalculix(f, s); };
  } else {
    read = [f = import::NastranFiles{ip.file, ip.bulk}](structure::fe::ImportSink& s) { import::readNastran(f, s); };
  }
  std::vector<std::string> names;
  for (const auto& n : cfg.stick.nodes) names.push_back(n.name);
  import::FeImporter imp(feParams(cfg), names, cfg.request());
  import::importWith(read, imp);
  note = ip.file + ": " + imp.report().text();
  grids = std::make_shared<structure::GridModel>(imp.grids());
  return imp.model();
}

}  // namespace

std::shared_ptr<const structure::ModeShapes> ModeCache::get(const structure::StickParams& p, int count) {
  const std::string key = structure::fingerprint(p) + "\nmodes " + std::to_string(count);
  auto it = shapes_.find(key);
  if (it != shapes_.end()) {
    ++hits_;
    return it->second;
  }
  auto sh = std::make_shared<const structure::ModeShapes>(structure::solveModes(structure::StickModel(p), count));
  ++solved_;
  shapes_.emplace(key, sh);
  return sh;
}

const ModeCache::Imported& ModeCache::imported(const std::string& key, const std::function<Imported()>& read) {
  auto it = imported_.find(key);
  if (it != imported_.end()) {
    ++hits_;
    return it->second;
  }
  Imported m = read();
  ++solved_;
  return imported_.emplace(key, std::move(m)).first->second;
}

namespace {

// What an imported model depends on: its files (name, size, modification time), the
// import's settings, the node names and the run's request.
std::string importKey(const config::RunConfig& cfg) {
  const config::ImportParams& ip = cfg.imported;
  std::string k = std::to_string(static_cast<int>(cfg.structure_type)) + "\n";
  for (const std::string& f : {ip.file, ip.dat, ip.inp, ip.bulk}) {
    k += quote(f) + ":";
    std::error_code ec;
    if (!f.empty()) {
      const auto size = std::filesystem::file_size(f, ec);
      const auto time = std::filesystem::last_write_time(f, ec);
      k += std::to_string(ec ? 0 : size) + "," + std::to_string(ec ? 0 : time.time_since_epoch().count());
    }
    k += "\n";
  }
  auto num = [&](double v) {
    appendShortest(k, v);
    k += ',';
  };
  num(ip.use_mass_table ? 1 : 0);
  for (const auto& pm : ip.mass_table) {
    for (double v : {static_cast<double>(pm.grid), pm.mass, pm.dx, pm.dy, pm.dz, pm.ixx, pm.iyy}) num(v);
  }
  num(ip.modes);
  num(ip.rigid_below);
  num(cfg.stick.gravity);
  num(cfg.stick.damping);
  for (const auto& n : cfg.stick.nodes) k += quote(n.name) + ",";
  return k + "\n" + structure::fingerprint(cfg.request());
}

}  // namespace

std::string modelKey(const config::RunConfig& cfg) {
  return cfg.importedStructure() ? "imported\n" + importKey(cfg)
                                 : "stick\n" + structure::fingerprint(cfg.stick) + "\nmodes " + std::to_string(modesUsed(cfg));
}

int modesUsed(const config::RunConfig& cfg) {
  const config::AnalysisParams& a = cfg.analysis;
  return a.synthesizes() ? std::max(a.th_modes, a.fd_modes) : a.th_modes;
}

Model buildModel(const config::RunConfig& cfg, ModeCache* cache, bool all_modes) {
  Model m{cfg, {}, {}, {}, {}, {}};
  std::string note;
  try {
    if (cfg.importedStructure()) {
      if (cache) {
        const ModeCache::Imported& im = cache->imported(importKey(cfg), [&] {
          ModeCache::Imported r;
          r.modes = importedModel(cfg, r.grids, r.note);
          return r;
        });
        m.modes = im.modes;
        m.grids = im.grids;
        note = im.note;
      } else {
        m.modes = importedModel(cfg, m.grids, note);
      }
    } else {
      // The producer: the stick model (a beam is one), its modes, the run's rows and maps.
      const structure::StickModel stick(cfg.stick);
      const int used = modesUsed(cfg);
      for (const char* key : {"th_modes", "fd_modes"}) {
        const int v = std::string(key) == "th_modes" ? cfg.analysis.th_modes : cfg.analysis.fd_modes;
        if (v > stick.dofs() && (key[0] == 't' || cfg.analysis.synthesizes()))
          throw ConfigError("", std::string("analysis.") + key,
                            "got " + std::to_string(v) + "; expected at most the model's " +
                                std::to_string(stick.dofs()) + " modes");
      }
      const int count = all_modes ? 0 : used;
      const auto shapes = cache ? cache->get(cfg.stick, count)
                                : std::make_shared<const structure::ModeShapes>(structure::solveModes(stick, count));
      m.modes = structure::buildModalModel(stick, *shapes, cfg.request());
      m.eigensolver = structure::eigenSolverName(shapes->solver);
    }
    if (cfg.lift.enabled()) {
      // The lift's nodes were inputs (a gear's node shares the gear's): one lift input.
      const std::vector<int> inputs = cfg.request().gear_nodes;
      std::vector<double> weight(inputs.size(), 0.0);
      for (size_t k = 0; k < cfg.lift.nodes.size(); ++k) {
        const size_t i = static_cast<size_t>(std::find(inputs.begin(), inputs.end(), cfg.lift.nodes[k]) - inputs.begin());
        weight[i] = cfg.lift.fractions[k] / m.modes.gear_count[i];
      }
      m.modes.foldLiftInputs(static_cast<int>(inputs.size() - cfg.gears.size()), weight);
    }
    for (const structure::CutParams& cut : cfg.cuts) {
      if (!cut.components) continue;
      const auto& names = m.modes.channel_names;
      const auto it = std::find(names.begin(), names.end(), cut.name + ".fs");
      if (it == names.end())
        throw ConfigError("", "cut." + cut.name + ".components",
                          "true, but the model has no channel " + cut.name + ".fs; expected output.recovery with \"fs\"");
      m.modes.addForceComponents(static_cast<int>(it - names.begin()));
    }
    const int nr = static_cast<int>(m.modes.rigid.size());
    if (cfg.analysis.th_modes < nr)
      throw ConfigError("", "analysis.th_modes",
                        "got " + std::to_string(cfg.analysis.th_modes) + "; expected at least the model's " +
                            std::to_string(nr) + " rigid-body modes");
    for (const char* key : {"th_modes", "fd_modes"}) {
      const int v = std::string(key) == "th_modes" ? cfg.analysis.th_modes : cfg.analysis.fd_modes;
      if (v > m.modes.modes() && (key[0] == 't' || cfg.analysis.synthesizes()))
        throw ConfigError("", std::string("analysis.") + key,
                          "got " + std::to_string(v) + "; expected at most the model's " +
                              std::to_string(m.modes.modes()) + " modes");
    }
    if (cfg.analysis.method == config::Method::Iterative && cfg.analysis.first_pass_tolerance != 0 &&
        cfg.analysis.first_pass_tolerance < toleranceInUse(cfg.analysis))
      throw ConfigError("", "analysis.first_pass_tolerance",
                        "got " + shortest(cfg.analysis.first_pass_tolerance) + "; expected at least the tolerance in use, " +
                            shortest(toleranceInUse(cfg.analysis)) + " (analysis.tolerance)");
    // Each gear on its own track (sharing what can be shared); the statics on the
    // heights under the wheels at t = 0.
    const std::vector<double> x0 = timehist::gearStartPositions(cfg.gears, cfg.motion);
    std::vector<double> ys, heights;
    for (const auto& gp : cfg.gears) ys.push_back(gp.y);
    m.tracks = runway::Profile::tracks(cfg.runway, ys);
    for (size_t g = 0; g < cfg.gears.size(); ++g) heights.push_back(m.tracks[g].height(x0[g]));
    // The iterative hybrid couples every load mode with the gears: its statics are theirs.
    const int static_modes = cfg.analysis.method == config::Method::Iterative
                                 ? std::max(cfg.analysis.th_modes, cfg.analysis.fd_modes)
                                 : cfg.analysis.th_modes;
    m.statics = statics::solveStatics(m.modes.truncated(static_modes), cfg.gears, heights,
                                      timehist::Lift(cfg.lift).force(cfg.motion.speed));
  } catch (const ConfigError& e) {
    if (!e.file().empty()) throw;
    throw ConfigError(cfg.file, e.key(), e.detail());
  }
  if (!note.empty()) spdlog::info("{}", note);
  return m;
}

void saveModalModel(const Model& model, const std::string& path) {
  const config::RunConfig& cfg = model.cfg;
  import::ModalSave s;
  s.model = &model.modes;
  s.source = cfg.file;
  for (const auto& g : cfg.gears) s.gears.push_back(cfg.stick.nodes[g.node].name);
  structure::GridModel grids;
  if (model.grids) {
    // An import keeps shapes only where the run needs them: w at the gears.
    s.grids = model.grids.get();
    s.slopes = false;
    for (const auto& g : cfg.gears) s.shape_grids.push_back(g.node);
    s.shapes = model.modes.gear_rows;
  } else {
    // A stick model: every node, its shapes, and its masses lumped (elements half to
    // each end, with the torsion inertia on the element's axis) for cuts made later.
    const structure::StickModel stick(cfg.stick);
    const structure::ModeShapes sh = structure::solveModes(stick);
    grids.gravity = cfg.stick.gravity;
    grids.symmetric = cfg.stick.symmetric;
    for (const auto& n : cfg.stick.nodes) {
      structure::GridPoint p;
      p.name = n.name;
      p.x = n.x;
      p.y = n.y;
      grids.grids.push_back(p);
    }
    for (int e = 0; e < stick.elements(); ++e) {
      const structure::StickElement& el = cfg.stick.elements[e];
      const double half = 0.5 * el.mass_per_length * stick.length(e), ip = 0.5 * el.polar_inertia * stick.length(e);
      const Eigen::Vector2d d = stick.direction(e);
      for (int k : {el.a, el.b}) grids.grids[k].addMass(half, 0, 0, ip * d.y() * d.y(), ip * d.x() * d.x());
    }
    for (const auto& lm : cfg.stick.masses) grids.grids[lm.node].addMass(lm.mass, lm.dx, lm.dy, lm.jy, lm.jx);
    s.grids = &grids;
    s.shapes.setZero(3 * stick.nodes(), sh.phi.cols());
    for (int k = 0; k < stick.nodes(); ++k) {
      s.shape_grids.push_back(k);
      for (int d = 0; d < 3; ++d) {
        const int i = stick.dof(k, static_cast<structure::Dof>(d));
        if (i >= 0) s.shapes.row(3 * k + d) = sh.phi.row(i);
      }
    }
  }
  import::writeModalFile(path, s);
}

namespace {

// Default windows, from the benchmark (tools/bench, synth_bench): the recurrence and
// the direct time history cost the same per sample in any window and run fastest in
// short ones (the chunks stay in cache; 128 samples: 20 % less CPU than 1024 on the
// reference); the FFT path's transforms cost less per sample in long ones.
constexpr int kShortWindow = 128, kFftWindow = 1024;
// The default dopri5 tolerances (timehist::kDirectTolerance, kHybridTolerance). The direct method's error is the integrator's: 1e-8 puts
// it at 3.3e-6 % of range, RK4's at the same dt. The hybrid's time history only feeds
// the synthesis, whose first-order hold of the strut forces costs 6.0e-4 % of range at
// the default dt: 1e-7 keeps the integrator's share at 2.8e-5 % (a twentieth) and the
// hybrid's error against the converged answer unchanged (docs/verification.md), for
// 36 % fewer steps.

double toleranceInUse(const config::AnalysisParams& a) {
  if (a.tolerance > 0) return a.tolerance;
  // The iterative hybrid is after the direct method's accuracy: its tolerance.
  return a.method == config::Method::Hybrid ? timehist::kHybridTolerance : timehist::kDirectTolerance;
}

// Auto: the cheapest backend by a flop model per sample (calibrated by tests/bench/):
// the recurrence costs every mode; the FFT and split paths only the modes that outlive
// a window (FFT: per-mode FFT, ~150 flops per mode-sample; split: their recurrence)
// plus transforms per gear and channel.
synth::Backend chooseBackend(config::SynthChoice c, const structure::ModalModel& modes,
                             int gears, int channels, const config::AnalysisParams& a) {
  switch (c) {
    case config::SynthChoice::Fft: return synth::Backend::Fft;
    case config::SynthChoice::Recurrence: return synth::Backend::Recurrence;
    case config::SynthChoice::Split: return synth::Backend::Split;
    case config::SynthChoice::Auto: break;
  }
  const std::vector<int> flex = modes.flexible();
  const int mf = static_cast<int>(flex.size());
  const int w = a.window > 0 ? a.window : kFftWindow;  // the FFT paths' window
  int slow = 0;
  for (int j : flex) {
    slow += !synth::decaysWithin(modes.omega(j), modes.zeta(j), a.dt * a.fd_stride, w / a.fd_stride + 2);
  }
  const double n = 2.0 * w, per_transform = 2.5 * n * std::log2(n) / w;
  const double per_mode = 10.0 + 3.0 * channels;  // a mode's step and its map to the channels
  const double transforms = (gears + channels) * per_transform + 8.0 * gears * channels * (n / 2 + 1) / w;
  const double rec = mf * per_mode;
  const double fft = slow * (150.0 + 3.0 * channels) + transforms;
  const double split = slow * per_mode + transforms;
  if (rec <= split && rec <= fft) return synth::Backend::Recurrence;
  return split <= fft ? synth::Backend::Split : synth::Backend::Fft;
}

timehist::IntegratorParams integratorParams(const config::AnalysisParams& a) {
  timehist::IntegratorParams ip;
  ip.scheme = a.integrator == config::Integrator::Dopri5 ? timehist::Scheme::Dopri5
                                                          : timehist::Scheme::Rk4;
  ip.tolerance = toleranceInUse(a);
  return ip;
}

synth::SynthParams synthParams(const structure::ModalModel& modes, const std::vector<int>& flex,
                               const config::AnalysisParams& a, synth::Backend backend,
                               const loads::LoadRecovery& loads) {
  // The flexible modes; the rigid ones come from the time history.
  const int mf = static_cast<int>(flex.size()), ng = modes.gears();
  synth::SynthParams p;
  p.omega = modes.omega(flex);
  p.zeta = modes.zeta(flex);
  p.gen_mass = modes.gen_mass(flex);
  p.participation.resize(mf, ng + (modes.hasLift() ? 1 : 0));
  for (int g = 0; g < ng; ++g) p.participation.col(g) = modes.participation(g)(flex);
  if (modes.hasLift()) p.participation.col(ng) = modes.lift_row(flex);  // the lift, after the gears
  p.dt = a.dt * a.fd_stride;
  p.window = a.window / a.fd_stride + 2;  // the most synthesis samples one window holds
  p.backend = backend;
  if (backend != synth::Backend::Recurrence) {
    // The load channels as outputs: fast modes go straight into transfer functions.
    p.out_q = loads.mapQ()(Eigen::all, flex);
    p.out_v = loads.mapV()(Eigen::all, flex);
    p.out_a = loads.mapA()(Eigen::all, flex);
  }
  return p;
}

}  // namespace

Simulation::Simulation(const Model& model)
    : m_(model),
      hybrid_(model.cfg.analysis.synthesizes()),
      th_modes_(model.modes.truncated(model.cfg.analysis.th_modes)),
      load_modes_(model.modes.truncated(hybrid_ ? model.cfg.analysis.fd_modes
                                                : model.cfg.analysis.th_modes)),
      th_(th_modes_, model.cfg.gears, model.statics, model.tracks, model.cfg.motion,
          model.cfg.analysis.dt, integratorParams(model.cfg.analysis), model.cfg.lift),
      loads_(load_modes_),
      kept_loads_(loads_),
      gear_q_(model.cfg.output.gear_channels),
      motion_(model.cfg.motion),
      lift_(model.cfg.lift) {
  const auto& cfg = model.cfg;
  lift0_ = model.statics.lift;
  // Channels: gear quantities grouped by quantity, gears fore to aft; then loads.
  for (loads::GearQuantity q : gear_q_) {
    for (const auto& g : cfg.gears) {
      names_.push_back(g.name + "." + loads::gearQuantityName(q));
      units_.push_back(loads::gearQuantityUnit(q));
    }
  }
  names_.insert(names_.end(), loads_.names().begin(), loads_.names().end());
  units_.insert(units_.end(), loads_.units().begin(), loads_.units().end());
  for (std::string& u : units_) u = cfg.units.name(u);

  n_samples_ = static_cast<long>(std::floor(cfg.motion.duration / cfg.analysis.dt + 1e-9)) + 1;
  for (timehist::EventKind k : cfg.analysis.stop_on) stop_on_[static_cast<int>(k)] = true;
  const int ng = static_cast<int>(cfg.gears.size());
  if (hybrid_) backend_ = chooseBackend(cfg.analysis.synth, load_modes_, ng, loads_.channels(), cfg.analysis);
  a_ = cfg.analysis;
  a_.tolerance = toleranceInUse(a_);
  if (a_.quasi_static_above == 0) a_.quasi_static_above = 0.5 / a_.dt;  // the default: the Nyquist frequency
  if (a_.first_pass_tolerance == 0) a_.first_pass_tolerance = kFirstPassLooser * a_.tolerance;
  if (a_.window == 0) a_.window = hybrid_ && backend_ != synth::Backend::Recurrence ? kFftWindow : kShortWindow;
  const int w = a_.window;
  const int pl = load_modes_.modes();
  modal_ = stream::Chunk(w, 3 * th_.modes(), cfg.analysis.dt);
  gear_ = stream::Chunk(w, 4 * ng, cfg.analysis.dt);
  if (cfg.analysis.method == config::Method::Iterative && a_.iteration_window < w) {
    modal_it_ = stream::Chunk(a_.iteration_window, modal_.columns(), cfg.analysis.dt);
    gear_it_ = stream::Chunk(a_.iteration_window, gear_.columns(), cfg.analysis.dt);
  }
  out_ = stream::Chunk(w, static_cast<int>(names_.size()), cfg.analysis.dt);
  std::vector<double> loads0;
  fs0_ = th_.staticStrutForces();
  ft0_ = th_.staticTireForces();
  for (int g = 0; g < ng; ++g) loads0.push_back(model.statics.gears[g].load);
  // The load modes start static: their response to the time history's static strut loads.
  q_load0_ = hybrid_ ? statics::staticResponse(load_modes_, loads0, lift0_) : model.statics.q;
  flex_ = load_modes_.flexible();
  flex_pos_.assign(pl, -1);
  for (size_t k = 0; k < flex_.size(); ++k) flex_pos_[flex_[k]] = static_cast<int>(k);
  if (hybrid_) {
    synth_ = std::make_unique<synth::Synth>(synthParams(load_modes_, flex_, a_, backend_, loads_));
    const int k = cfg.analysis.fd_stride;
    const int wc = w / k + 2;
    const double fdt = cfg.analysis.dt * k;
    if (k > 1) {
      modal_c_ = stream::Chunk(wc, modal_.columns(), fdt);
      gear_c_ = stream::Chunk(wc, gear_.columns(), fdt);
    }
    u_ = stream::Chunk(wc, ng + (lift_.enabled() ? 1 : 0), fdt);
    syn_ = stream::Chunk(wc, 3 * synth_->outputModes(), fdt);  // no columns for the fast modes
    // Load modes kept as modal outputs: rigid and every flexible mode not in the
    // synthesis's transfer functions (those are held at their statics here).
    std::vector<char> fast(pl, 0);
    for (int j : synth_->fastModes()) fast[flex_[j]] = 1;
    for (int j = 0; j < pl; ++j) {
      if (!fast[j]) keep_.push_back(j);
    }
    kept_loads_ = loads_.restricted(keep_, q_load0_);
    load_modal_ = stream::Chunk(wc, 3 * static_cast<int>(keep_.size()), fdt);
    fast_out_ = stream::Chunk(wc, loads_.channels(), fdt);
  } else {
    for (int j = 0; j < pl; ++j) keep_.push_back(j);
  }

  // The higher modes at the attachments: the load modes past the time history's.
  iterative_ = cfg.analysis.method == config::Method::Iterative;
  const int p = th_.modes(), m_hi = std::max(0, pl - p);
  if (iterative_ || (a_.decoupling_estimate && m_hi > 0 && a_.fd_stride == 1)) {
    const int ni = ng + (lift_.enabled() ? 1 : 0);
    Eigen::MatrixXd part(m_hi, ni), rows(ng, m_hi);
    for (int g = 0; g < ng; ++g) {
      part.col(g) = load_modes_.participation(g).tail(m_hi);
      rows.row(g) = load_modes_.gear_rows.row(g).tail(m_hi);
    }
    if (lift_.enabled()) part.col(ng) = load_modes_.lift_row.tail(m_hi);
    // The iterative hybrid needs the exact response between samples; the plain hybrid's
    // decoupling estimate (an estimate) the Hermite interpolant of the exact samples, which
    // costs a fine model's thousand modes one recurrence step a sample, not a sincos each
    // at every evaluation.
    const auto between = iterative_ ? synth::BetweenSamples::Exact : synth::BetweenSamples::Hermite;
    hi_ = std::make_unique<synth::HigherModes>(load_modes_.omega.tail(m_hi), load_modes_.zeta.tail(m_hi),
                                               load_modes_.gen_mass.tail(m_hi), part, rows, cfg.analysis.dt,
                                               iterative_ ? std::min(a_.iteration_window, w) : w, between,
                                               2.0 * std::numbers::pi * a_.quasi_static_above);
    cheap_passes_ = iterative_ && a_.cheap_passes && hi_->dynamicModes() >= kCheapFrom;
    causal_first_ = iterative_ && a_.causal_first_pass && hi_->canFollow();
    if (hi_->quasiStaticModes() > 0)
      spdlog::info("coupling: {} higher modes exact, {} above {} [1/time] by their static flexibility "
                   "(analysis.quasi_static_above)",
                   hi_->dynamicModes(), hi_->quasiStaticModes(), shortest(a_.quasi_static_above));
    if (iterative_ && hi_->polynomialOrder() > 0)
      spdlog::info("coupling: the exact modes between samples by their Hermite polynomial of degree {}",
                   2 * hi_->polynomialOrder() + 1);
    hu_ = stream::Chunk(w, ni, cfg.analysis.dt);
    hu_last_ = hu_;
    // A window's steps: rarely more than one per sample (the steps grow past dt but for
    // a few after each kink), so the record does not grow in the steady state.
    steps_.steps.reserve(static_cast<size_t>(w) + 16);
    if (iterative_) {
      // Without higher modes there is nothing to see: the plain time history, one pass.
      if (m_hi > 0) th_.setAttachmentInput(hi_.get());
      th_start_ = th_.initialState();
      for (int g = 0; g < ng; ++g) scale_.push_back(std::abs(fs0_[g]));
      // A gear without a static load (lifted off) is measured against the largest one.
      const double big = *std::max_element(scale_.begin(), scale_.end());
      for (double& sc : scale_) sc = std::max(sc, 1e-3 * big);
      const int depth = a_.anderson_depth;
      if (depth > 0 && m_hi > 0) {
        // Over the inputs' rows as they are (sample-major): the gears' columns weighed
        // against their scale; the lift's (exact, the same in every pass) adds nothing.
        const int span = std::min(a_.iteration_window, w);
        mix_ = std::make_unique<Anderson>(span * ni, depth);
        mix_w_.assign(static_cast<size_t>(span) * ni, 1.0);
        for (int i = 0; i < span; ++i)
          for (int g = 0; g < ng; ++g) mix_w_[static_cast<size_t>(i) * ni + g] = 1.0 / scale_[g];
      }
    } else {
      shadow_ = std::make_unique<timehist::TimeHistory>(th_modes_, cfg.gears, model.statics, model.tracks, cfg.motion,
                                                        cfg.analysis.dt, integratorParams(cfg.analysis), cfg.lift);
      shadow_->setAttachmentInput(hi_.get());
      // The shadow takes the plain time history's steps of the window (cut at its end),
      // which runs first: the first correction then differs from the plain pass by the
      // input only, and needs no error control of its own.
      th_.recordSteps(&steps_);
      shadow_->replaySteps(&steps_);
      modal_s_ = modal_;
      gear_s_ = gear_;
    }
  }

  if (lift_.enabled()) inputs_ = stream::Chunk(std::max(w, w / cfg.analysis.fd_stride + 2), ng + 1, cfg.analysis.dt);
  // Static values: the channels of the static state (q = q_0, rates and accelerations 0).
  stream::Chunk modal0(1, 3 * pl, cfg.analysis.dt), gear0(1, gear_.columns(), cfg.analysis.dt);
  modal0.rows = gear0.rows = 1;
  modal0.data.row(0).head(pl) = q_load0_.transpose();
  for (int g = 0; g < ng; ++g) {
    const auto& gs = model.statics.gears[g];
    gear0.data(0, g) = fs0_[g];
    gear0.data(0, ng + g) = ft0_[g];
    gear0.data(0, 2 * ng + g) = gs.stroke;
  }
  stream::Chunk out(1, out_.columns(), cfg.analysis.dt);
  fillChannels(loads_, modal0, gear0, out);
  static_.assign(out.data.data(), out.data.data() + out.columns());
}

stream::SummaryLayout Simulation::summaryLayout() const {
  const config::RunConfig& cfg = m_.cfg;
  stream::SummaryLayout l;
  l.names = names_;
  l.static_values = static_;
  l.units = units_;
  for (const std::string& unit : units_) {
    l.kinds.push_back(unit == structure::pointQuantityUnit(structure::PointQuantity::AccelerationG)
                          ? stream::ChannelKind::AccelerationG
                          : stream::ChannelKind::Other);
  }
  l.ride_threshold = cfg.output.ride_threshold;
  const timehist::Motion& motion = motion_;
  l.aircraft_position = [motion, x0 = cfg.motion.start](double t) { return x0 + motion.distance(t); };
  const int ng = static_cast<int>(cfg.gears.size());
  for (int g = 0; g < ng; ++g) {
    l.gears.push_back(cfg.gears[g].name);
    l.static_tire_forces.push_back(ft0_[g]);
    l.tire_columns.push_back(static_cast<int>(loads::GearQuantity::TireForce) * ng + g);  // gear chunk blocks
  }
  l.gear_position = [motion, x0 = timehist::gearStartPositions(cfg.gears, cfg.motion)](int g, double t) {
    return x0[static_cast<size_t>(g)] + motion.distance(t);
  };
  l.fatigue.rainflow = cfg.output.rainflow;
  l.fatigue.psd_segment = cfg.output.psd ? cfg.output.psd_segment : 0;
  if (!cfg.output.crossings.empty()) {
    l.fatigue.crossings.assign(names_.size(), {});
    for (const auto& [name, levels] : cfg.output.crossings) {
      const auto it = std::find(names_.begin(), names_.end(), name);
      if (it == names_.end()) {
        const bool bare = std::all_of(name.begin(), name.end(), [](char ch) {
          return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
        });
        throw ConfigError(cfg.file, "output.crossings." + (bare ? name : quote(name)),
                          "got a channel this run does not have; expected one of its channels: " +
                              quotedList(names_));
      }
      l.fatigue.crossings[static_cast<size_t>(it - names_.begin())] = levels;
    }
  }
  return l;
}

void Simulation::checkBounds(const stream::Chunk& out, int every) const {
  // A response past the sanity bound (or not a number) stops the run before it is written.
  const double bound = m_.cfg.analysis.response_bound;
  for (int i = out.firstRowOf(every); i < out.rows; i += every) {
    for (int c = 0; c < out.columns(); ++c) {
      const double v = out.data(i, c);
      if (std::abs(v) <= bound) continue;
      const std::string& name = names_[c];
      std::string gear_name;  // the gear, if the channel is one of a gear's
      for (const auto& g : m_.cfg.gears) {
        if (name.rfind(g.name + ".", 0) == 0) gear_name = g.name;
      }
      throw NumericalError(out.time(i), gear_name,
                           "channel " + name + " = " + shortest(v) +
                               " is beyond the sanity bound analysis.response_bound = " + shortest(bound));
    }
  }
}

void Simulation::checkState(const SimulationState& st, const std::string& file) const {
  const SimulationState ref = initialState();
  const bool ok = st.th.x.size() == ref.th.x.size() && st.th.x0.size() == ref.th.x0.size() &&
                  st.th.k.rows() == ref.th.k.rows() && st.th.k.cols() == ref.th.k.cols() &&
                  st.synth.x.rows() == ref.synth.x.rows() && st.synth.x.cols() == ref.synth.x.cols() &&
                  st.synth.f.size() == ref.synth.f.size() && st.synth.tail.rows() == ref.synth.tail.rows() &&
                  st.synth.tail.cols() == ref.synth.tail.cols() && st.th.step >= 0 &&
                  st.th.step <= n_samples_ && (st.th.step % out_.capacity() == 0 || finished(st)) &&
                  st.coupling.hi.x.rows() == ref.coupling.hi.x.rows() && st.coupling.hi.x.cols() == ref.coupling.hi.x.cols() &&
                  st.coupling.hi.u.size() == ref.coupling.hi.u.size() &&
                  st.coupling.u_before.rows() == ref.coupling.u_before.rows() &&
                  st.coupling.u_before.cols() == ref.coupling.u_before.cols() &&
                  st.coupling.shadow.x.size() == ref.coupling.shadow.x.size() &&
                  st.coupling.shadow.x0.size() == ref.coupling.shadow.x0.size() &&
                  st.coupling.shadow.k.size() == ref.coupling.shadow.k.size() &&
                  st.coupling.decoupling.size() == ref.coupling.decoupling.size() &&
                  (!hi_ || st.coupling.failed_at >= 0 || st.coupling.hi.step == st.th.step);
  if (!ok) throw ConfigError(file, "", "checkpoint state does not fit this model; expected one written by this config");
}

SimulationState Simulation::initialState() const {
  SimulationState st{th_.initialState(), synth_ ? synth_->initialState() : synth::SynthState{}, {}};
  if (hi_) st.coupling.hi = hi_->initialState();
  if (iterative_) st.coupling.u_before = Eigen::MatrixXd::Zero(2, static_cast<Eigen::Index>(fs0_.size()));
  if (shadow_) {
    st.coupling.shadow = shadow_->initialState();
    st.coupling.decoupling.assign(fs0_.size(), 0.0);
  }
  return st;
}

void Simulation::fillChannels(const loads::LoadRecovery& loads, const stream::Chunk& modal,
                              const stream::Chunk& gear, stream::Chunk& out, int every) const {
  const int ng = static_cast<int>(m_.cfg.gears.size());
  out.first_step = modal.first_step;
  out.rows = modal.rows;
  out.dt = modal.dt;
  const int first = out.firstRowOf(every);
  int col = 0;
  for (loads::GearQuantity q : gear_q_) {
    const int block = static_cast<int>(q);  // gear chunk blocks follow GearQuantity order
    for (int g = 0; g < ng; ++g, ++col) {
      for (int i = first; i < out.rows; i += every) out.data(i, col) = gear.data(i, block * ng + g);
    }
  }
  if (!lift_.enabled()) {
    loads.apply(modal, gear, out, col, every);
    return;
  }
  // The load maps' inputs: the strut forces, then the lift at each row's time.
  inputs_.first_step = gear.first_step;
  inputs_.rows = gear.rows;
  inputs_.dt = gear.dt;
  for (int i = first; i < gear.rows; i += every) {
    for (int g = 0; g < ng; ++g) inputs_.data(i, g) = gear.data(i, g);
    inputs_.data(i, ng) = lift_.force(motion_.speed(gear.time(i)));
  }
  loads.apply(modal, inputs_, out, col, every);
}

void Simulation::strutInputs(const stream::Chunk& gear, stream::Chunk& u) const {
  const int ng = static_cast<int>(fs0_.size());
  // Strut-force increments about the static state drive the linear modes.
  u.first_step = gear.first_step;
  u.rows = gear.rows;
  for (int i = 0; i < gear.rows; ++i) {
    for (int g = 0; g < ng; ++g) u.data(i, g) = gear.data(i, g) - fs0_[g];
    // The lift's increment, held like the strut forces (first order between samples).
    if (lift_.enabled()) u.data(i, ng) = lift_.force(motion_.speed(gear.time(i))) - lift0_;
  }
}

void Simulation::iterate(SimulationState& st, int rows, timehist::RowSelection sel) {
  // The passes run over iteration windows (analysis.iteration_window samples), each
  // converged before the next: a pass sees the coupling over a shorter span, so fewer
  // are needed, and the synthesis still takes the whole window.
  const int sub = std::min(a_.iteration_window, rows);
  if (sub >= rows) {
    iterateSpan(st, rows, sel, modal_, gear_);
    return;
  }
  const long first = st.th.step;
  for (int off = 0; off < rows; off += sub) {
    const int n = std::min(sub, rows - off);
    iterateSpan(st, n, sel, modal_it_, gear_it_);
    modal_.data.middleRows(off, n) = modal_it_.data.topRows(n);
    gear_.data.middleRows(off, n) = gear_it_.data.topRows(n);
  }
  for (stream::Chunk* ch : {&modal_, &gear_}) {
    ch->first_step = first;
    ch->rows = rows;
    ch->dt = modal_it_.dt;
  }
}

void Simulation::iterateSpan(SimulationState& st, int rows, timehist::RowSelection sel, stream::Chunk& modal,
                             stream::Chunk& gear) {
  CouplingState& c = st.coupling;
  const int ng = static_cast<int>(fs0_.size());
  th_start_ = st.th;
  const int most = a_.max_iterations;
  // The first pass: the inputs held at the last window's last sample (the lift's exact).
  // A causal one (see below) sees each sample's as it makes them, and those ahead on the
  // parabola through the last three: from the start, the last window's (u_before). Its
  // first samples' forces depend on their own inputs through the higher modes' response
  // within the sample interval; held, they were its largest error (the moonshot's 16 s
  // case: ~2e-5 of static at its second and third samples against ~3e-6 later on).
  // The first pass leads (cannot end the window) after a window of more than one pass.
  const bool first_leads = most > 1 && c.last_passes > 1;
  const bool causal_start = first_leads && causal_first_;  // the first pass causal (below)
  hu_.first_step = st.th.step;
  hu_.rows = rows;
  for (int g = 0; g < ng; ++g) {
    const BackwardParabola p(c.hi.u(g), c.u_before(0, g), c.u_before(1, g));
    for (int i = 0; i < rows; ++i) hu_.data(i, g) = causal_start ? p.at(i + 1.0) : c.hi.u(g);
  }
  if (lift_.enabled()) {
    for (int i = 0; i < rows; ++i) hu_.data(i, ng) = lift_.force(motion_.speed(hu_.time(i))) - lift0_;
  }
  double change = 0.0, before = 0.0;  // the last pass's change and the one before's
  bool exact = !cheap_passes_;
  int pass = 0, mixed = 0;  // passes so far, and those the mix has seen
  bool quiet = false;       // a causal first pass that moved little from its start
  for (;;) {
    ++pass;
    if (pass > 1) st.th = th_start_;
    th_.clearEvents();  // only the last pass's are the run's
    // The second pass chooses the window's steps for the later ones, which take them
    // again, so that those differ by their input only, not by the error control's choice
    // of steps too (which would leave a change between passes at the integrator's
    // tolerance). Not the first pass's: its input (held) has none of the later ones'
    // variation within a step — at the mat's first breakpoint, the hold of the forces
    // after it moves the attachments in the sample interval before it, which the first
    // pass's long static step would spread over the samples before it (3.5e-8 of the
    // static strut force on the reference, where the adaptive passes keep below 1e-9).
    th_.recordSteps(pass == 2 ? &steps_ : nullptr);
    th_.replaySteps(pass > 2 ? &steps_ : nullptr);
    // The early passes only lead the input towards the fixed point: they see the exact
    // modes through the cubic Hermite interpolant of their exact sample states (one
    // recurrence step a sample, a cubic an evaluation; its error moves the strut forces
    // by < 1e-5 of static on the 1202-mode beam), the later ones exactly. Exact from the
    // pass after a change of at most kCheapUntil × the tolerance, or one that did not
    // halve the change before it; the first pass is exact after a window that took one
    // (a quiet stretch: it is the last one again) and at the start, the second after a
    // causal first one that moved little (kQuietLead); the last allowed pass is exact.
    // A window ends on an exact pass only. Where the exact modes are few (fewer than
    // kCheapFrom), their evaluation costs less than the half pass more that this takes
    // on average, and every pass is exact.
    const bool cheap = !exact && pass < most &&
                       (pass == 1 ? first_leads
                                  : !(pass == 2 && quiet) && change > kCheapUntil * a_.iteration_tolerance &&
                                        change <= 0.5 * before);
    exact = !cheap;
    // The first pass after a window of more than one takes looser steps (its integration
    // error, ~first_pass_tolerance, is far below its held input's, ~1e-2 of static) and
    // cannot end the window. The second pass, whose steps the later ones replay, and
    // every later one take the tolerance in use.
    const bool leading = pass == 1 && first_leads;
    const bool loose = leading && a_.first_pass_tolerance > a_.tolerance;
    th_.setTolerance(loose ? a_.first_pass_tolerance : a_.tolerance);
    // That pass is causal where the higher modes can follow: they see each sample's strut
    // forces as the pass makes them, the later samples' extrapolated, instead of the
    // last window's held (its own forces in place of a guess for all but the step ahead).
    const bool causal = pass == 1 && causal_start;
    hi_->setBetween(cheap ? synth::BetweenSamples::Hermite : synth::BetweenSamples::Exact);
    hi_->setWindow(c.hi, hu_);
    if (causal) hi_->follow(fs0_.data(), ng);
    th_.setCausal(causal);
    // A pass that cannot end the window (cheap or causal) records the strut forces alone:
    // its modal rows and other gear quantities are the last pass's to write (with the
    // summary's extremes at every sample, the full rows' right-hand side was a fifth of
    // the pass's).
    const bool leads = (cheap || causal) && hi_->modes() > 0;
    th_.process(st.th, rows, modal, gear, leads ? timehist::RowSelection::strutForcesOnly(sel.strut) : sel);
    if (causal) {
      hi_->follow(nullptr, 0);
      th_.setCausal(false);
    }
    std::swap(hu_, hu_last_);
    strutInputs(gear, hu_);
    before = pass == 1 ? std::numeric_limits<double>::infinity() : change;  // a causal one's: ∞
    change = 0.0;
    for (int i = 0; i < rows; ++i) {
      for (int g = 0; g < ng; ++g) change = std::max(change, std::abs(hu_.data(i, g) - hu_last_.data(i, g)) / scale_[g]);
    }
    // A causal pass's input is its own output, but for the step ahead: no residual. The
    // next pass takes its forces as they are and is the first the mix sees.
    if (causal) {
      quiet = change <= kQuietLead * a_.iteration_tolerance;
      change = std::numeric_limits<double>::infinity();
      continue;
    }
    if ((exact && !loose && change <= a_.iteration_tolerance) || hi_->modes() == 0) break;
    if (pass < most && mix_) {
      // The next pass's input: Anderson's mix of the passes so far (the residual weighed
      // as the change is, per gear against its scale), in place of this pass's forces.
      // The lift's column, the same in every pass, has no residual and stays exact.
      const int n = rows * static_cast<int>(hu_.data.cols());
      if (mixed++ == 0) mix_->reset(n, mix_w_.data());
      mix_->step(hu_last_.data.data(), hu_.data.data(), hu_.data.data());
    }
    if (pass == most) {
      const double t0 = hu_.time(0), t1 = hu_.time(rows - 1);
      const std::string what = "iterative hybrid: the window t = " + shortest(t0) + " … " + shortest(t1) +
                               " did not converge: its strut forces changed by " + shortest(change) +
                               " of the static strut force in the last of analysis.max_iterations = " +
                               std::to_string(most) + " passes; expected at most analysis.iteration_tolerance = " +
                               shortest(a_.iteration_tolerance);
      if (a_.stop_unconverged) throw NumericalError(t0, "", what + " (analysis.nonconvergence = \"warn\" goes on)");
      // Said once; the summary counts them all (iterations.unconverged).
      if (c.unconverged == 0) {
        spdlog::warn("{}; going on (analysis.nonconvergence = \"warn\"; the summary counts the windows that do not "
                     "converge as iterations.unconverged)", what);
      } else {
        spdlog::debug("{}; going on", what);
      }
      ++c.unconverged;
      break;
    }
  }
  // The inputs at the two samples before the window's last, for the next one's start
  // (a short window's reach back into the last one's).
  for (int g = 0; g < ng; ++g) {
    auto back = [&](int j) {  // j ≥ 1 samples before the window's last
      return j < rows ? hu_.data(rows - 1 - j, g) : j == rows ? c.hi.u(g) : c.u_before(j - rows - 1, g);
    };
    const double b1 = back(1), b2 = back(2);
    c.u_before(0, g) = b1;
    c.u_before(1, g) = b2;
  }
  // The higher modes go on with the strut forces of the last pass (the synthesis's).
  hi_->setBetween(synth::BetweenSamples::Exact);
  hi_->setWindow(c.hi, hu_);
  hi_->commit(c.hi);
  ++c.windows;
  c.iterations += pass;
  c.most_iterations = std::max<long>(c.most_iterations, pass);
  c.last_passes = pass;
}

void Simulation::firstCorrection(SimulationState& st, int rows, timehist::RowSelection sel) {
  CouplingState& c = st.coupling;
  if (c.failed_at >= 0) return;
  const int ng = static_cast<int>(fs0_.size());
  // The shadow sees the higher modes' response to the plain time history's strut forces.
  strutInputs(gear_, hu_);
  hi_->setWindow(c.hi, hu_);
  try {
    shadow_->process(c.shadow, rows, modal_s_, gear_s_, timehist::RowSelection::strutForcesOnly(sel.strut));
  } catch (const NumericalError& e) {
    shadow_->clearEvents();
    c.failed_at = e.time();
    spdlog::warn("decoupling estimate: its time history failed at t = {} ({}); the estimate covers the run before it",
                 shortest(e.time()), e.what());
    return;
  }
  shadow_->clearEvents();
  for (int i = 0; i < rows; ++i) {
    for (int g = 0; g < ng; ++g) c.decoupling[g] = std::max(c.decoupling[g], std::abs(gear_s_.data(i, g) - gear_.data(i, g)));
  }
  hi_->commit(c.hi);
}

void Simulation::synthesize(SimulationState& st, const stream::Chunk& modal,
                            const stream::Chunk& gear, int every) {
  const int rows = modal.rows;
  const int pt = th_.modes(), pk = static_cast<int>(keep_.size()), mf = synth_->outputModes();
  strutInputs(gear, u_);
  synth_->process(st.synth, u_, syn_, &fast_out_, every);
  // Kept load modes: rigid from the time history, flexible from the synthesis plus statics.
  load_modal_.first_step = modal.first_step;
  load_modal_.rows = rows;
  for (int i = load_modal_.firstRowOf(every); i < rows; i += every) {
    for (int k = 0; k < pk; ++k) {
      const int j = keep_[k], f = flex_pos_[j] < 0 ? -1 : synth_->column(flex_pos_[j]);
      if (f < 0) {  // rigid: the time history's (its modes begin with every rigid one)
        for (int b = 0; b < 3; ++b) load_modal_.data(i, b * pk + k) = modal.data(i, b * pt + j);
        continue;
      }
      load_modal_.data(i, k) = q_load0_(j) + syn_.data(i, f);
      load_modal_.data(i, pk + k) = syn_.data(i, mf + f);
      load_modal_.data(i, 2 * pk + k) = syn_.data(i, 2 * mf + f);
    }
  }
}

namespace {

// The rows of `in` on the grid of every k-th step, into `out` (k > 1).
void decimate(const stream::Chunk& in, int k, stream::Chunk& out) {
  out.first_step = (in.first_step + k - 1) / k;
  out.rows = 0;
  for (int i = 0; i < in.rows; ++i) {
    if ((in.first_step + i) % k == 0) out.data.row(out.rows++) = in.data.row(i);
  }
}

}  // namespace

namespace {

// What happened, with its value: "strut bottoming (stroke 10.02 > 10)". Into a stack
// buffer, so that reporting an event does not allocate.
void describeEvent(spdlog::memory_buf_t& buf, const timehist::Event& e, const gear::GearParams& gp,
                   const runway::Profile& track) {
  auto out = std::back_inserter(buf);
  switch (e.kind) {
    case timehist::EventKind::StrutBottoming:
      fmt::format_to(out, "strut bottoming (stroke {:.7g} > {:.7g})", e.value, gp.stroke_max);
      break;
    case timehist::EventKind::TopOut:
      fmt::format_to(out, "top-out (stroke {:.7g} < 0)", e.value);
      break;
    case timehist::EventKind::TireLiftoff:
      fmt::format_to(out, "tire liftoff (tire force 0, deflection {:.6g})", e.value);
      break;
    case timehist::EventKind::TireTouchdown:
      fmt::format_to(out, "tire touchdown (tire force {:.6g})", e.value);
      break;
    case timehist::EventKind::OffProfile:
      fmt::format_to(out, "off profile (past the last point of runway.{} at {:.6g})",
                     track.tableEnds()[static_cast<size_t>(e.feature)].name, e.value);
      break;
    case timehist::EventKind::StaticStroke:
      fmt::format_to(out, "static stroke {:.6g} above 90 % of the stroke {:.6g}", e.value, gp.stroke_max);
      break;
  }
}

std::string_view text(const spdlog::memory_buf_t& buf) { return {buf.data(), buf.size()}; }

}  // namespace

void Simulation::reportStaticEvents(stream::Summary* summary) const {
  // A wheel that starts before a table's first point runs on its first elevation, held,
  // until it gets there (as one past the last point runs on the last: off_profile): said
  // when that is ground the runway does not have (an elevation other than 0, as a
  // measured profile's; a bump's table that starts at 0 is flat runway before it).
  const auto& tracks = m_.tracks;
  for (int g = 0; g < static_cast<int>(tracks.size()); ++g) {
    const double x0 = th_.gearPosition(g, 0.0);
    for (std::size_t i = 0; i < tracks[g].tableEnds().size(); ++i) {
      const runway::TableEnd& e = tracks[g].tableEnds()[i];
      if (!(x0 < e.first)) continue;
      const double r = tracks[g].tableAt(i, x0).height;
      if (r != 0.0)
        spdlog::warn("runway: t = 0: gear {}: at X = {:.6g}, before the first point of runway.{} at {:.6g}; "
                     "it runs on the table's first elevation {:.6g}, held, until it gets there",
                     m_.cfg.gears[g].name, x0, e.name, e.first, r);
    }
  }
  const statics::StaticEquilibrium& st = m_.statics;
  for (int g : st.warning_gears) {
    const gear::GearParams& gp = m_.cfg.gears[g];
    const timehist::Event e{0.0, g, timehist::EventKind::StaticStroke, st.gears[g].stroke, -1};
    spdlog::memory_buf_t what;
    describeEvent(what, e, gp, m_.tracks[g]);
    spdlog::warn("event: t = 0: gear {}: {}", gp.name, text(what));
    if (summary) summary->countEvent(gp.name, timehist::eventKindName(e.kind));
  }
}

void Simulation::reportEvents(stream::Summary* summary, double until) {
  // The adaptive scheme's last step may end after the run's last sample.
  until = std::min(until, static_cast<double>(n_samples_ - 1) * m_.cfg.analysis.dt);
  for (const timehist::Event& e : th_.events()) {
    if (e.time > until) break;  // in time order
    const gear::GearParams& gp = m_.cfg.gears[e.gear];
    spdlog::memory_buf_t what;
    describeEvent(what, e, gp, m_.tracks[e.gear]);
    spdlog::warn("event: t = {:.7g}: gear {}: {}", e.time, gp.name, text(what));
    const std::string_view kind = timehist::eventKindName(e.kind);
    if (summary) summary->countEvent(gp.name, kind);
    if (stop_on_[static_cast<int>(e.kind)]) {
      th_.clearEvents();
      throw NumericalError(e.time, gp.name,
                           std::string(text(what)) + "; analysis.stop_on lists \"" + std::string(kind) + "\"");
    }
  }
  th_.clearEvents();
}

void Simulation::advance(SimulationState& st, const std::vector<stream::Sink*>& sinks,
                         stream::Summary* summary) {
  const int k = hybrid_ ? a_.fd_stride : 1;
  const int stride = a_.output_stride / k;  // on the grid of the channels
  // The channels are needed on the output rows, or at every sample for the summary's
  // extremes; the synthesis needs the strut forces on its whole grid.
  const int every = summary ? 1 : stride;
  timehist::RowSelection sel{every * k, hybrid_ ? k : every * k};
  const int rows = static_cast<int>(std::min<long>(modal_.capacity(), n_samples_ - st.th.step));
  // Each stage's wall time into stages_ (a clock read between stages: ~20 ns each).
  using clock = std::chrono::steady_clock;
  auto mark = clock::now();
  auto lap = [&mark](double& total) {
    const auto now = clock::now();
    total += std::chrono::duration<double>(now - mark).count();
    mark = now;
  };
  // The stream: time history → (synthesis) → loads → summary and sinks.
  try {
    if (iterative_) {
      iterate(st, rows, sel);
    } else {
      th_.process(st.th, rows, modal_, gear_, sel);
    }
  } catch (const NumericalError& e) {
    reportEvents(summary, e.time());  // what led up to the fault
    throw;
  }
  reportEvents(summary, std::numeric_limits<double>::infinity());
  lap(iterative_ ? stages_.coupling : stages_.time_history);
  if (shadow_) {
    firstCorrection(st, rows, sel);
    lap(stages_.coupling);
  }
  coupling_.decoupling = st.coupling.decoupling;
  coupling_.failed_at = st.coupling.failed_at;
  coupling_.windows = st.coupling.windows;
  coupling_.iterations = st.coupling.iterations;
  coupling_.most_iterations = st.coupling.most_iterations;
  coupling_.unconverged = st.coupling.unconverged;
  const stream::Chunk* gc = &gear_;  // the gear quantities on the rows of out_
  if (hybrid_) {
    // The synthesis step may be a multiple of the time history's: its samples of the forces.
    const stream::Chunk* mc = &modal_;
    if (k > 1) {
      decimate(modal_, k, modal_c_);
      decimate(gear_, k, gear_c_);
      mc = &modal_c_;
      gc = &gear_c_;
      if (mc->rows == 0) return;
    }
    synthesize(st, *mc, *gc, every);
    lap(stages_.synthesis);
    fillChannels(kept_loads_, load_modal_, *gc, out_, every);
    if (!synth_->fastModes().empty()) {
      // The fast modes' part of the load channels, from the transfer functions.
      const int col0 = out_.columns() - loads_.channels();
      for (int i = out_.firstRowOf(every); i < out_.rows; i += every) {
        for (int c = 0; c < loads_.channels(); ++c) out_.data(i, col0 + c) += fast_out_.data(i, c);
      }
    }
  } else {
    fillChannels(loads_, modal_, gear_, out_, every);
  }
  checkBounds(out_, every);
  lap(stages_.recovery);
  if (summary) summary->update(out_, gc);
  lap(stages_.summary);
  double written = 0;  // the sinks' time in the system's writes, before and after
  for (const stream::Sink* s : sinks) written -= s->writeSeconds();
  for (stream::Sink* s : sinks) s->write(out_, stride);
  for (int i = 0; i < out_.rows; ++i) output_rows_ += (out_.first_step + i) % stride == 0;
  for (const stream::Sink* s : sinks) written += s->writeSeconds();
  stages_.writing += written;
  lap(stages_.output);
}

RunStats Simulation::stats(double wall_seconds) const {
  RunStats stats;
  stats.steps = n_samples_ - 1;
  stats.output_rows = output_rows_;
  stats.rhs_evaluations = th_.rhsEvaluations();
  stats.accepted_steps = th_.acceptedSteps();
  stats.rejected_steps = th_.rejectedSteps();
  stats.split_steps = th_.splitSteps();
  stats.wall_seconds = wall_seconds;
  stats.peak_rss_bytes = stream::peakRssBytes();
  stats.stages = stages_;
  stats.decoupling = coupling_.decoupling;
  stats.decoupling_failed_at = coupling_.failed_at;
  stats.windows = coupling_.windows;
  stats.iterations = coupling_.iterations;
  stats.most_iterations = coupling_.most_iterations;
  stats.unconverged = coupling_.unconverged;
  return stats;
}

RunStats Simulation::run(const std::vector<stream::Sink*>& sinks, stream::Summary* summary,
                         const Progress& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  for (stream::Sink* s : sinks) s->begin(names_);
  SimulationState st = initialState();
  output_rows_ = 0;
  reportStaticEvents(summary);
  DriveOptions opt;
  opt.progress = progress;
  drive(*this, st, sinks, summary, opt);
  return stats(std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count());
}

}  // namespace taxidyn::run
