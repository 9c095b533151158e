#include "taxidyn/timehist/time_history.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"

namespace taxidyn::timehist {

TimeHistory::TimeHistory(const structure::ModalModel& modes,
                         const std::vector<gear::GearParams>& gears,
                         const statics::StaticEquilibrium& statics,
                         const std::vector<runway::Profile>& tracks, const MotionParams& motion,
                         double dt, IntegratorParams ip, const LiftParams& lift)
    : p_(modes.modes()),
      gears_(gears),
      motion_(motion),
      lift_(lift),
      dt_(dt),
      ip_(ip) {
  const int ng = static_cast<int>(gears.size());
  x0_ = gearStartPositions(gears, motion);
  phig_.resize(p_, ng);
  partic_.resize(p_, ng);
  for (int g = 0; g < ng; ++g) {
    const gear::GearParams& gp = gears[g];
    const gear::GearStatic& gs = statics.gears[g];
    tracks_.push_back(&tracks[g]);
    r0_.push_back(statics.runway_height[g]);
    s0_.push_back(gs.stroke);
    delta0_.push_back(gs.tire_deflection);
    fs0_.push_back(gear::strutForce(gp, gs.stroke, 0.0).total());
    ft0_.push_back(gear::tireForce(gp, gs.tire_deflection, 0.0));
    mu_.push_back(gp.unsprung_weight / modes.gravity);
    phig_.col(g) = modes.gear_rows.row(g).transpose();
    partic_.col(g) = modes.participation(g);
  }
  q0_ = statics.q.head(p_);
  if (lift_.enabled()) {
    if (!modes.hasLift()) throw std::invalid_argument("TimeHistory: a lift without the model's lift row (ModalModel::foldLiftInputs)");
    lift0_ = statics.lift;
    lift_row_ = modes.lift_row;
  }
  // Kinks in time: the schedule's knots and the times V passes the lift table's speeds
  // (all of them: a dopri5 step may end past the run's end).
  kink_times_ = motion_.kinkTimes(std::numeric_limits<double>::infinity(),
                                  lift_.enabled() ? lift_.kinkSpeeds() : std::vector<double>{});
  eq_ = ModalCoefficients(modes.omega, modes.zeta, modes.gen_mass);
  const int n = 2 * p_ + 2 * ng;
  work_.resize(n);
  for (Eigen::VectorXd* v : {&xs_, &xe_, &err_}) v->setZero(n);
  cont_.setZero(n, 5);
  dfs_.assign(ng, 0.0);
  w_.assign(ng, 0.0);
  wd_.assign(ng, 0.0);
  piece_.assign(ng, 0.0);
  breaks_.reserve(64);
  eval_.resize(ng);
  // kBatchSamples samples, then one slot for the right-hand side.
  bat_t_.assign(kBatchSamples + 1, 0.0);
  bat_row_.assign(kBatchSamples, 0);
  bat_full_.assign(kBatchSamples, 0);
  bat_x_.setZero(n, kBatchSamples);
  bat_piece_.assign(static_cast<size_t>(kBatchSamples) * ng, 0.0);
  bat_w_.assign(static_cast<size_t>(kBatchSamples) * ng, 0.0);
  bat_wd_.assign(static_cast<size_t>(kBatchSamples) * ng, 0.0);
  for (auto* v : {&again_w_, &again_wd_, &again_s_, &again_sd_, &again_f_}) v->assign(static_cast<size_t>(ng), 0.0);
  for (std::vector<double>* v : {&bat_s_, &bat_sd_, &bat_f_}) v->assign((kBatchSamples + 1) * ng, 0.0);
  watch_a_.resize(ng);
  watch_b_.resize(ng);
  watch_c_.resize(ng);
  for (int g = 0; g < ng; ++g) {
    const std::vector<runway::TableEnd>& ends = tracks[g].tableEnds();
    for (size_t e = 0; e < ends.size(); ++e) track_ends_.push_back({g, static_cast<int>(e), ends[e].x});
  }
  // Events are rare: a window's worth fits without growing (it grows if ever needed).
  events_.reserve(256);
}

TimeHistoryState TimeHistory::initialState() const {
  const int n = 2 * p_ + 2 * gears();
  TimeHistoryState st;
  st.x = Eigen::VectorXd::Zero(n);
  if (ip_.scheme == Scheme::Dopri5) {
    st.x0 = Eigen::VectorXd::Zero(n);
    st.k = Eigen::MatrixXd::Zero(n, 7);
    st.h_next = dt_;
  }
  return st;
}

void TimeHistory::process(TimeHistoryState& st, int rows, stream::Chunk& modal,
                          stream::Chunk& gear, RowSelection sel) {
  modal.first_step = gear.first_step = st.step;
  modal.rows = gear.rows = rows;
  watch_carried_ = false;  // the state may have been restored since the last call
  inputChanged();          // and the input set anew
  if (ip_.scheme == Scheme::Dopri5) {
    if (record_) {
      if (record_ == replay_) throw std::invalid_argument("TimeHistory: recording steps into the record it replays");
      record_->steps.clear();
      // The step in progress: its dense output gives the first samples (a plain time
      // history's last step of a window goes past the window's end).
      if (st.h > 0.0) record_->steps.push_back({st.t0, st.h, st.h_next});
    }
    replay_next_ = 0;
    replay_off_ = false;
    processDopri(st, rows, modal, gear, sel);
  } else {
    processRk4(st, rows, modal, gear);
  }
  st.rhs_evaluations = rhs_count_;
  st.split_steps = split_count_;
  st.accepted_steps = accepted_;
  st.rejected_steps = rejected_;
}

void TimeHistory::record(int i, const Eigen::VectorXd& x, stream::Chunk& modal,
                         stream::Chunk& gear) const {
  const int ng = gears();
  for (int j = 0; j < p_; ++j) {
    modal.data(i, j) = q0_(j) + x(j);
    modal.data(i, p_ + j) = x(p_ + j);
    modal.data(i, 2 * p_ + j) = work_.k1(p_ + j);
  }
  for (int g = 0; g < ng; ++g) {
    gear.data(i, g) = eval_[g].strut_force;
    gear.data(i, ng + g) = eval_[g].tire_force;
    gear.data(i, 2 * ng + g) = eval_[g].stroke;
    gear.data(i, 3 * ng + g) = eval_[g].stroke_rate;
  }
}

void TimeHistory::kinematics(int g, double t, const Eigen::VectorXd& x, double& s,
                             double& sd) const {
  const gear::GearParams& gp = gears_[g];
  // Attachment motion from the modes; stroke and rate relative to the unsprung mass.
  double za = 0.0, zad = 0.0;
  for (int j = 0; j < p_; ++j) {
    za += phig_(j, g) * x(j);
    zad += phig_(j, g) * x(p_ + j);
  }
  const int iu = 2 * p_, iv = 2 * p_ + gears();
  s = s0_[g] + x(iu + g) - za - w_[g];
  sd = x(iv + g) - zad - wd_[g];
  if (gear::airExhausted(gp, s)) {
    throw NumericalError(t, gp.name,
                         "stroke s = " + shortest(s) + " exhausts the air volume (A_a·s = " +
                             shortest(gp.piston_area * s) + ", V_0 = " +
                             shortest(gp.air_volume) + ")");
  }
}

void TimeHistory::strutForces(int k0, int nk) {
  const int ng = gears(), e0 = k0 * ng;
  gear::strutForceTotals(gears_.data(), ng, &bat_s_[e0], &bat_sd_[e0], &bat_f_[e0], nk * ng);
}

void TimeHistory::checkStrutForces(int k) const {
  const int ng = gears();
  for (int e = k * ng; e < (k + 1) * ng; ++e) {
    if (!std::isfinite(bat_f_[e])) {
      const gear::GearParams& gp = gears_[e % ng];
      throw NumericalError(bat_t_[k], gp.name,
                           "non-finite strut force " + shortest(bat_f_[e]) + " at stroke " +
                               shortest(bat_s_[e]) + ", rate " + shortest(bat_sd_[e]));
    }
  }
}

void TimeHistory::rhs(double t, const Eigen::VectorXd& x, const double* x_piece,
                      Eigen::VectorXd& xdot, GearEval* eval, Watch* watched) {
  // The right-hand side's slot of the batch, after the samples' (which may be pending).
  constexpr int k = kBatchSamples;
  bat_t_[k] = t;
  attachmentAt(t);
  for (int g = 0; g < gears(); ++g) kinematics(g, t, x, bat_s_[k * gears() + g], bat_sd_[k * gears() + g]);
  strutForces(k, 1);
  checkStrutForces(k);
  rhsWithStrutForces(k, x, x_piece, xdot, eval, watched);
}

void TimeHistory::rhsWithStrutForces(int k, const Eigen::VectorXd& x, const double* x_piece,
                                     Eigen::VectorXd& xdot, GearEval* eval, Watch* watched) {
  ++rhs_count_;
  const int ng = gears();
  const int iu = 2 * p_, iv = 2 * p_ + ng;
  const double t = bat_t_[k];
  const double* const s_k = &bat_s_[k * ng];
  const double* const sd_k = &bat_sd_[k * ng];
  for (int g = 0; g < ng; ++g) {
    const gear::GearParams& gp = gears_[g];
    const double zu = x(iu + g), zud = x(iv + g);
    const double s = s_k[g], sd = sd_k[g], fs = bat_f_[k * ng + g];
    // Tire on the runway piece under the wheel.
    const runway::ProfileSample r = tracks_[g]->evalOnPiece(gearPosition(g, t), x_piece[g]);
    const double delta = delta0_[g] + (r.height - r0_[g]) - zu;
    const double deltad = r.slope * motion_.speed(t) - zud;
    const double ft = gear::tireForce(gp, delta, deltad);
    if (!std::isfinite(ft)) {
      throw NumericalError(t, gp.name,
                           "non-finite tire force " + shortest(ft) + " at deflection " +
                               shortest(delta) + ", rate " + shortest(deltad));
    }
    dfs_[g] = fs - fs0_[g];
    xdot(iu + g) = zud;
    xdot(iv + g) = ((ft - ft0_[g]) - dfs_[g]) / mu_[g];
    if (eval) eval[g] = {fs, ft, s, sd};
    if (watched) {
      const double kd = gp.tire_stiffness * delta;  // as watch() has it
      watched[g] = {s, std::min(kd, kd + gp.tire_damping * deltad), delta, ft};
    }
  }
  // Modal equations in increments about the static state (the lift's too, if any).
  const double dl = lift_row_.size() ? lift_.force(motion_.speed(t)) - lift0_ : 0.0;
  for (int j = 0; j < p_; ++j) {
    double f = 0.0;
    for (int g = 0; g < ng; ++g) f += partic_(j, g) * dfs_[g];
    if (lift_row_.size()) f += lift_row_(j) * dl;
    xdot(j) = x(p_ + j);
    xdot(p_ + j) = eq_.acceleration(j, f, x(j), x(p_ + j));
  }
}

void TimeHistory::watch(double t, const Eigen::VectorXd& x, Watch* out) const {
  const int ng = gears();
  const int iu = 2 * p_, iv = 2 * p_ + ng;
  attachmentAt(t);
  for (int g = 0; g < ng; ++g) {
    const gear::GearParams& gp = gears_[g];
    double za = w_[g];
    for (int j = 0; j < p_; ++j) za += phig_(j, g) * x(j);
    const double zu = x(iu + g), zud = x(iv + g);
    const double xg = gearPosition(g, t);
    const runway::ProfileSample r = tracks_[g]->eval(xg);
    const double delta = delta0_[g] + (r.height - r0_[g]) - zu;
    const double deltad = r.slope * motion_.speed(t) - zud;
    const double kd = gp.tire_stiffness * delta;
    out[g] = {s0_[g] + zu - za, std::min(kd, kd + gp.tire_damping * deltad), delta,
              gear::tireForce(gp, delta, deltad)};
  }
}

void TimeHistory::detectEvents(double ta, double tb) {
  const size_t first = events_.size();
  // Crossing time of a level by linear interpolation of the quantity within the step.
  auto when = [&](double qa, double qb, double level) {
    const double th = std::clamp((qa - level) / (qa - qb), 0.0, 1.0);
    return ta + th * (tb - ta);
  };
  for (int g = 0; g < gears(); ++g) {
    const Watch& a = watch_a_[g];
    const Watch& b = watch_b_[g];
    const double smax = gears_[g].stroke_max;
    if (a.stroke <= smax && b.stroke > smax)
      events_.push_back({when(a.stroke, b.stroke, smax), g, EventKind::StrutBottoming, b.stroke, -1});
    if (a.stroke >= 0.0 && b.stroke < 0.0)
      events_.push_back({when(a.stroke, b.stroke, 0.0), g, EventKind::TopOut, b.stroke, -1});
    const bool on_a = a.contact > 0.0, on_b = b.contact > 0.0;
    if (on_a && !on_b) events_.push_back({when(a.contact, b.contact, 0.0), g, EventKind::TireLiftoff, b.delta, -1});
    if (!on_a && on_b) events_.push_back({when(a.contact, b.contact, 0.0), g, EventKind::TireTouchdown, b.tire, -1});
  }
  // The runway position is X(t) in closed form: the crossing of a table's end is exact.
  for (const TrackEnd& e : track_ends_) {
    if (gearPosition(e.gear, ta) < e.x && e.x <= gearPosition(e.gear, tb))
      events_.push_back({timeAtPosition(e.gear, e.x), e.gear, EventKind::OffProfile, e.x, e.feature});
  }
  if (events_.size() > first + 1) sortEvents(first);
}

void TimeHistory::sortEvents(size_t first) {
  // Steps follow each other in time; within one, the events by time (then gear, kind).
  std::sort(events_.begin() + static_cast<std::ptrdiff_t>(first), events_.end(), [](const Event& a, const Event& b) {
    if (a.time != b.time) return a.time < b.time;
    return a.gear != b.gear ? a.gear < b.gear : a.kind < b.kind;
  });
}

void TimeHistory::processRk4(TimeHistoryState& st, int rows, stream::Chunk& modal,
                             stream::Chunk& gear) {
  const int ng = gears();
  const double eps = 1e-9 * dt_;
  for (int i = 0; i < rows; ++i) {
    const double a = static_cast<double>(st.step) * dt_;
    const double b = static_cast<double>(st.step + 1) * dt_;
    if (input_) input_->from(a);
    // Split the step at every time a wheel crosses a profile breakpoint.
    breaks_.clear();
    breaks_.push_back(a);
    // The breakpoints come in time order, each more than eps after the one before.
    if (ip_.breaks == Breakpoints::Split) {
      for (double tb = nextBreakTime(a + eps); tb < b - eps; tb = nextBreakTime(tb + eps)) breaks_.push_back(tb);
    }
    breaks_.push_back(b);
    if (breaks_.size() > 2) ++split_count_;

    for (size_t k = 0; k + 1 < breaks_.size(); ++k) {
      const double t0 = breaks_[k], t1 = breaks_[k + 1];
      if (t1 - t0 <= eps && k > 0) continue;  // coincident breakpoints
      for (int g = 0; g < ng; ++g) piece_[g] = gearPosition(g, 0.5 * (t0 + t1));
      if (k == 0) {
        // The sample at t_n: state and derivative (right-hand pieces at a kink), and what
        // the events watch there: the end of the step before, the start of this one.
        rhs(a, st.x, piece_.data(), work_.k1, eval_.data(), watch_b_.data());
        record(i, st.x, modal, gear);
        if (causal_ && input_) {
          input_->sampled(st.step, &gear.data(i, 0));
          inputChanged();
        }
        if (i > 0) detectEvents(static_cast<double>(st.step - 1) * dt_, a);
        std::swap(watch_a_, watch_b_);
      }
      auto f = [&](double t, const Eigen::VectorXd& x, Eigen::VectorXd& xdot) {
        rhs(t, x, piece_.data(), xdot, nullptr);
      };
      rk4Step(f, t0, t1, st.x, work_, k == 0 ? FirstStage::Given : FirstStage::Evaluate);
    }
    ++st.step;
    if (!st.x.allFinite()) {
      throw NumericalError(static_cast<double>(st.step) * dt_, "",
                           "the state became non-finite; expected a bounded response "
                           "(step too large for the model?)");
    }
  }
  if (rows > 0) {
    // The window's last step ends after its last sample: its end from the state.
    const double b = static_cast<double>(st.step) * dt_;
    watch(b, st.x, watch_b_.data());
    detectEvents(static_cast<double>(st.step - 1) * dt_, b);
  }
}

}  // namespace taxidyn::timehist
