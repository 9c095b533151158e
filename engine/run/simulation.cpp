#include "taxidyn/run/simulation.hpp"

#include <chrono>
#include <cmath>

#include "taxidyn/common/error.hpp"

namespace taxidyn::run {

Model buildModel(const config::RunConfig& cfg) {
  if (cfg.analysis.method == config::Method::Hybrid) {
    throw ConfigError(cfg.file, "analysis.method",
                      "\"hybrid\" is not available in this version; expected \"time-history\"");
  }
  structure::Beam beam(cfg.beam);
  Model m{cfg, structure::buildModalModel(beam), {}, runway::Profile(cfg.runway)};
  try {
    m.statics = timehist::solveStatics(m.modes, cfg.gears);
  } catch (const ConfigError& e) {
    throw ConfigError(cfg.file, e.key(), e.detail());
  }
  return m;
}

namespace {

std::vector<int> gearNodes(const std::vector<gear::GearParams>& gears) {
  std::vector<int> n;
  for (const auto& g : gears) n.push_back(g.node);
  return n;
}

const char* gearUnit(loads::GearQuantity q) {
  switch (q) {
    case loads::GearQuantity::StrutForce:
    case loads::GearQuantity::TireForce: return "force";
    case loads::GearQuantity::Stroke: return "length";
    case loads::GearQuantity::StrokeRate: return "length/time";
  }
  return "";
}

}  // namespace

Simulation::Simulation(const Model& model)
    : m_(model),
      th_modes_(model.modes.truncated(model.cfg.analysis.th_modes)),
      th_(th_modes_, model.cfg.gears, model.statics, model.runway, model.cfg.motion,
          model.cfg.analysis.dt),
      loads_(th_modes_, gearNodes(model.cfg.gears), model.cfg.cuts, model.cfg.output),
      gear_q_(model.cfg.output.gear_channels) {
  const auto& cfg = model.cfg;
  // Channels: gear quantities grouped by quantity, gears fore to aft; then loads.
  for (loads::GearQuantity q : gear_q_) {
    for (const auto& g : cfg.gears) {
      names_.push_back(g.name + "." + loads::gearQuantityName(q));
      units_.push_back(gearUnit(q));
    }
  }
  names_.insert(names_.end(), loads_.names().begin(), loads_.names().end());
  units_.insert(units_.end(), loads_.units().begin(), loads_.units().end());

  n_samples_ = static_cast<long>(std::floor(cfg.motion.duration / cfg.analysis.dt + 1e-9)) + 1;
  const int w = cfg.analysis.window;
  const int ng = static_cast<int>(cfg.gears.size());
  modal_ = stream::Chunk(w, 3 * th_.modes(), cfg.analysis.dt);
  gear_ = stream::Chunk(w, 4 * ng, cfg.analysis.dt);
  out_ = stream::Chunk(w, static_cast<int>(names_.size()), cfg.analysis.dt);

  // Static values: the channels of the static state (q = q_0, rates and accelerations 0).
  stream::Chunk modal0(1, modal_.columns(), cfg.analysis.dt), gear0(1, gear_.columns(), cfg.analysis.dt);
  modal0.rows = gear0.rows = 1;
  modal0.data.row(0).head(th_.modes()) = model.statics.q.head(th_.modes()).transpose();
  for (int g = 0; g < ng; ++g) {
    const auto& gs = model.statics.gears[g];
    gear0.data(0, g) = gear::strutForce(cfg.gears[g], gs.stroke, 0.0).total();
    gear0.data(0, ng + g) = gear::tireForce(cfg.gears[g], gs.tire_deflection, 0.0);
    gear0.data(0, 2 * ng + g) = gs.stroke;
  }
  stream::Chunk out(1, out_.columns(), cfg.analysis.dt);
  fillChannels(modal0, gear0, out);
  static_.assign(out.data.data(), out.data.data() + out.columns());
}

void Simulation::fillChannels(const stream::Chunk& modal, const stream::Chunk& gear,
                              stream::Chunk& out) const {
  const int ng = static_cast<int>(m_.cfg.gears.size());
  out.first_step = modal.first_step;
  out.rows = modal.rows;
  int col = 0;
  for (loads::GearQuantity q : gear_q_) {
    const int block = static_cast<int>(q);  // gear chunk blocks follow GearQuantity order
    for (int g = 0; g < ng; ++g, ++col) {
      for (int i = 0; i < out.rows; ++i) out.data(i, col) = gear.data(i, block * ng + g);
    }
  }
  loads_.apply(modal, gear, out, col);
}

RunStats Simulation::run(const std::vector<stream::Sink*>& sinks, stream::Summary* summary,
                         const Progress& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  const int stride = m_.cfg.analysis.output_stride;
  for (stream::Sink* s : sinks) s->begin(names_);
  timehist::TimeHistoryState st = th_.initialState();
  RunStats stats;
  // The stream: one window of samples at a time through every stage.
  while (st.step < n_samples_) {
    const int rows = static_cast<int>(std::min<long>(out_.capacity(), n_samples_ - st.step));
    th_.process(st, rows, modal_, gear_);
    fillChannels(modal_, gear_, out_);
    if (summary) summary->update(out_);
    for (stream::Sink* s : sinks) s->write(out_, stride);
    for (int i = 0; i < rows; ++i) stats.output_rows += (out_.first_step + i) % stride == 0;
    if (progress) progress(out_.time(rows - 1), m_.cfg.motion.duration);
  }
  for (stream::Sink* s : sinks) s->finish();
  stats.steps = n_samples_ - 1;
  stats.rhs_evaluations = th_.rhsEvaluations();
  stats.split_steps = th_.splitSteps();
  stats.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  stats.peak_rss_bytes = stream::peakRssBytes();
  return stats;
}

}  // namespace taxidyn::run
