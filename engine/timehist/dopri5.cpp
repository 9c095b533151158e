// The adaptive scheme of the time history: Dormand–Prince 5(4) (Hairer, Nørsett &
// Wanner, Solving ODEs I, DOPRI5) with its continuous extension, steps ending on
// every runway breakpoint, outputs by dense output at the sample times.
#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>

#include "taxidyn/common/error.hpp"
#include "taxidyn/common/format.hpp"
#include "taxidyn/timehist/time_history.hpp"

namespace taxidyn::timehist {

namespace {

// Butcher tableau (FSAL: the 7th stage is f at the step's end).
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784,
                 a76 = 11.0 / 84;
// Error weights (5th minus 4th order).
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;
// Dense output (contd5).
constexpr double d1 = -12715105075.0 / 11282082432, d3 = 87487479700.0 / 32700410799,
                 d4 = -10690763975.0 / 1880347072, d5 = 701980252875.0 / 199316789632,
                 d6 = -1453857185.0 / 822651844, d7 = 69997945.0 / 29380423;

}  // namespace

double TimeHistory::nextBreakTime(double t) const {
  double tb = runway::kNoBreak;
  for (int g = 0; g < gears(); ++g) {
    const double xb = tracks_[g]->nextBreak(gearPosition(g, t));
    if (xb < runway::kNoBreak) tb = std::min(tb, timeAtPosition(g, xb));
  }
  const auto it = std::upper_bound(kink_times_.begin(), kink_times_.end(), t);
  if (it != kink_times_.end()) tb = std::min(tb, *it);
  return tb;
}

void TimeHistory::denseCoefficients(const Eigen::VectorXd& x0, const Eigen::VectorXd& x1,
                                    const Eigen::MatrixXd& k, double h) {
  for (int j = 0; j < static_cast<int>(x0.size()); ++j) {
    const double r2 = x1(j) - x0(j);
    const double r3 = h * k(j, 0) - r2;
    cont_(j, 0) = x0(j);
    cont_(j, 1) = r2;
    cont_(j, 2) = r3;
    cont_(j, 3) = r2 - h * k(j, 6) - r3;
    cont_(j, 4) = h * (d1 * k(j, 0) + d3 * k(j, 2) + d4 * k(j, 3) + d5 * k(j, 4) +
                       d6 * k(j, 5) + d7 * k(j, 6));
  }
}

void TimeHistory::denseState(double th, Eigen::VectorXd& x) const {
  for (int j = 0; j < static_cast<int>(x.size()); ++j) {
    const double* r = &cont_(j, 0);
    x(j) = r[0] + th * (r[1] + (1.0 - th) * (r[2] + th * (r[3] + (1.0 - th) * r[4])));
  }
}

void TimeHistory::refineEvents(size_t first, double t, double h) {
  // Each crossing's quantity on the dense output, bracketed by regula falsi (Illinois):
  // the linear guess across a long step can be off by a good part of dt.
  for (size_t i = first; i < events_.size(); ++i) {
    Event& e = events_[i];
    if (e.kind == EventKind::OffProfile) continue;  // exact already
    const gear::GearParams& gp = gears_[e.gear];
    auto level = [&](const Watch& w) {
      switch (e.kind) {
        case EventKind::StrutBottoming: return w.stroke - gp.stroke_max;
        case EventKind::TopOut: return w.stroke;
        default: return w.contact;
      }
    };
    double ta = 0.0, qa = level(watch_a_[e.gear]), tb = 1.0, qb = level(watch_b_[e.gear]);
    int side = 0;  // which end stayed last time (Illinois halves its value)
    for (int it = 0; it < 40 && (tb - ta) * h > 1e-9 * dt_; ++it) {
      // The secant's zero, kept off the ends so that the bracket always shrinks.
      const double w = tb - ta;
      const double th = ta + w * std::clamp(qa / (qa - qb), 0.01, 0.99);
      denseState(th, xs_);
      watch(t + th * h, xs_, watch_c_.data());
      const double q = level(watch_c_[e.gear]);
      // The crossing lies where the quantity leaves the side it had at the start.
      if ((q > 0.0) == (qa > 0.0)) {
        ta = th, qa = q;
        if (side == -1) qb *= 0.5;
        side = -1;
      } else {
        tb = th, qb = q;
        if (side == 1) qa *= 0.5;
        side = 1;
      }
    }
    e.time = t + tb * h;  // the first point found past the crossing
  }
}

bool TimeHistory::replayedStep(double t, double tb, double& h, bool& on_break) {
  const double eps = 1e-9 * dt_;
  const std::vector<RecordedStep>& r = replay_->steps;
  // Past the recorded steps that end at t (or before).
  while (replay_next_ < r.size() && r[replay_next_].t0 + r[replay_next_].h <= t + eps) ++replay_next_;
  if (replay_next_ == r.size() || r[replay_next_].t0 > t + eps) return false;
  const RecordedStep& s = r[replay_next_];
  // Its length where it starts here (the same bits as the recorded pass's); else to its end.
  h = std::abs(s.t0 - t) <= eps ? s.h : (s.t0 + s.h) - t;
  // Cut by what the recorded pass did not end on: a breakpoint (another runway), the
  // window's end with an input (the shadow replays a plain time history's steps). A
  // recorded step that ends there already keeps its length.
  if (t + h > tb + eps) h = tb - t;
  if (input_ && t + h > window_end_ + eps) h = window_end_ - t;
  on_break = t + h >= tb - eps;  // as the error control has it, from the same t, h and tb
  return h > 0.0;
}

void TimeHistory::dopriStep(TimeHistoryState& st) {
  const double t = st.t0 + st.h;
  st.x0 = st.x;  // the new step starts where the last ended
  // End on the next breakpoint (so no step straddles a kink); pieces from the interior.
  const double tb = nextBreakTime(t + 1e-9 * dt_);
  double h_try = std::min(st.h_next, ip_.max_step);
  double h = h_try;
  bool on_break = false, on_end = false;
  bool replay = replay_ && !replay_off_;
  if (replay && !replayedStep(t, tb, h, on_break)) {
    spdlog::debug("time history: t = {}: no recorded step covers it; the rest of the window takes adaptive steps",
                  shortest(t));
    replay = false;
    replay_off_ = true;
    ++fallbacks_;
    h = h_try;
  }
  if (!replay) {
    if (t + h >= tb - 1e-9 * dt_) {
      h = tb - t;
      on_break = true;
    }
    if (input_ && window_end_ < tb - 1e-9 * dt_ && t + h >= window_end_ - 1e-9 * dt_) {
      // With an attachment input the step ends with the window (the input is known up to
      // there); the dynamics do not change there, so the step size goes on.
      h = window_end_ - t;
      on_break = false;
      on_end = true;
    }
  }
  if (input_) input_->from(t);
  Eigen::MatrixXd& k = st.k;
  if (st.fsal) k.col(0) = k.col(6);  // first same as last
  for (;;) {
    for (int g = 0; g < gears(); ++g) piece_[g] = gearPosition(g, t + 0.5 * h);
    auto f = [&](double tt, const Eigen::VectorXd& x, int col) {
      Eigen::VectorXd& out = work_.k2;  // scratch
      rhs(tt, x, piece_.data(), out, nullptr);
      k.col(col) = out;
    };
    const Eigen::VectorXd& x0 = st.x0;
    if (!st.fsal) {
      f(t, x0, 0);  // at the accepted state: a fault here is the run's
      st.fsal = true;  // k.col(0) is f(t, x0) on this step's pieces from here on
    }
    // A trial step may leave the model's range (a strut through its air volume):
    // that rejects the step; only a state reached by an accepted step is a fault.
    try {
    xs_.noalias() = x0 + h * (a21 * k.col(0));
    f(t + c2 * h, xs_, 1);
    xs_.noalias() = x0 + h * (a31 * k.col(0) + a32 * k.col(1));
    f(t + c3 * h, xs_, 2);
    xs_.noalias() = x0 + h * (a41 * k.col(0) + a42 * k.col(1) + a43 * k.col(2));
    f(t + c4 * h, xs_, 3);
    xs_.noalias() = x0 + h * (a51 * k.col(0) + a52 * k.col(1) + a53 * k.col(2) + a54 * k.col(3));
    f(t + c5 * h, xs_, 4);
    xs_.noalias() = x0 + h * (a61 * k.col(0) + a62 * k.col(1) + a63 * k.col(2) + a64 * k.col(3) +
                              a65 * k.col(4));
    f(t + h, xs_, 5);
    xe_.noalias() = x0 + h * (a71 * k.col(0) + a73 * k.col(2) + a74 * k.col(3) + a75 * k.col(4) +
                              a76 * k.col(5));
    f(t + h, xe_, 6);
    if (replay && !xe_.allFinite()) throw NumericalError(t + h, "", "the replayed step produced a non-finite state");
    } catch (const NumericalError& e) {
      if (replay) {
        // The recorded step does not suit this input: the error control takes over from
        // this step's start, as after a rejected trial.
        spdlog::debug("time history: t = {}: the replayed step of {} faulted ({}); the rest of the window takes "
                      "adaptive steps",
                      shortest(t), shortest(h), e.what());
        replay = false;
        replay_off_ = true;
        ++fallbacks_;
      } else if (h < 1e-6 * dt_) {
        throw;
      }
      ++rejected_;
      h *= 0.2;
      on_break = on_end = false;
      continue;
    }
    double fac = 1.0;
    if (!replay) {
      err_.noalias() = h * (e1 * k.col(0) + e3 * k.col(2) + e4 * k.col(3) + e5 * k.col(4) +
                            e6 * k.col(5) + e7 * k.col(6));
      // Mixed error norm: relative to the state, with a small absolute floor.
      const double rtol = ip_.tolerance, atol = 1e-3 * ip_.tolerance;
      double sum = 0.0;
      for (int i = 0; i < err_.size(); ++i) {
        const double sc = atol + rtol * std::max(std::abs(x0(i)), std::abs(xe_(i)));
        sum += (err_(i) / sc) * (err_(i) / sc);
      }
      const double e = std::sqrt(sum / static_cast<double>(err_.size()));
      if (!std::isfinite(e)) {
        throw NumericalError(t, "", "the adaptive step produced a non-finite state");
      }
      // Step-size control (safety 0.9, growth limited to [0.2, 5]).
      fac = e > 0.0 ? std::clamp(0.9 * std::pow(e, -0.2), 0.2, 5.0) : 5.0;
      if (e > 1.0) {
        ++rejected_;
        h *= std::max(fac, 0.2);
        on_break = on_end = false;
        // st.fsal stays: k.col(0) is still f(t, x0) on this step's pieces
        if (h < 1e-12 * dt_) throw NumericalError(t, "", "the adaptive step size fell below 1e-12·dt");
        continue;
      }
    }
    // Events of the accepted step, from its start and end states, then on its dense output.
    if (!watch_carried_) watch(t, x0, watch_a_.data());
    watch(t + h, xe_, watch_b_.data());
    const size_t first = events_.size();
    detectEvents(t, t + h);
    if (events_.size() > first) {
      denseCoefficients(x0, xe_, k, h);  // processDopri recomputes its own after a step
      refineEvents(first, t, h);
      sortEvents(first);
    }
    std::swap(watch_a_, watch_b_);  // this step's end is the next one's start
    watch_carried_ = true;
    st.t0 = t;
    st.h = h;
    st.x = xe_;
    if (replay) {
      st.h_next = replay_->steps[replay_next_].h_next;  // the recorded pass's, should it fall back
    } else {
      st.h_next = std::min(h * fac, ip_.max_step);
      if (on_end) st.h_next = std::max(st.h_next, h_try);  // not shortened by the window's end
    }
    if (on_break) st.h_next = dt_;  // the dynamics change at a kink: start small again
    st.fsal = !on_break;  // after a kink the next step's first stage uses the new piece
    if (record_) record_->steps.push_back({t, h, st.h_next});
    ++accepted_;
    return;
  }
}

void TimeHistory::tellCausal(int k, long step) {
  // Batch sample k's strut forces to the input; then once more, made with the attachments'
  // motion as it is with them told: that motion at the sample depends on the sample's own
  // input over the interval before it (the higher modes' response to its ramp, the
  // quasi-static ones' flexibility times it and its rate), which the sample's strokes
  // were made with extrapolated. Where the strut force's sensitivity to its own input is
  // large (its damping and smoothed friction at a stroke rate near zero, times the
  // quasi-static flexibility over a sample) the extrapolation's error fed back sample by
  // sample. The strokes move by the motion's change alone (the state is the sample's).
  const int ng = gears();
  double* f = &bat_f_[static_cast<size_t>(k) * ng];
  input_->sampled(step, f);
  inputChanged();
  input_->at(bat_t_[k], again_w_.data(), again_wd_.data());
  for (int g = 0; g < ng; ++g) {
    const size_t e = static_cast<size_t>(k) * ng + g;
    again_s_[g] = bat_s_[e] - (again_w_[g] - bat_w_[e]);
    again_sd_[g] = bat_sd_[e] - (again_wd_[g] - bat_wd_[e]);
  }
  gear::strutForceTotals(gears_.data(), ng, again_s_.data(), again_sd_.data(), again_f_.data(), ng);
  for (int g = 0; g < ng; ++g) {
    if (!std::isfinite(again_f_[g])) return;  // (a stroke past the air volume's): as told
  }
  for (int g = 0; g < ng; ++g) {
    const size_t e = static_cast<size_t>(k) * ng + g;
    f[g] = again_f_[g];
    bat_s_[e] = again_s_[g];
    bat_sd_[e] = again_sd_[g];
  }
  input_->sampled(step, f);
  inputChanged();
}

void TimeHistory::processDopri(TimeHistoryState& st, int rows, stream::Chunk& modal,
                               stream::Chunk& gear, RowSelection sel) {
  // The dense output's coefficients per state (r1 … r5), computed once per step for
  // all the samples in it; stale at the start of every window (the state may have been
  // restored from a checkpoint).
  bool stale = true;
  int nb = 0;  // samples in the strut-force batch
  if (input_) {
    window_end_ = static_cast<double>(st.step + rows) * dt_;
    st.fsal = false;  // the input may have changed since the state was made
  }
  auto flush = [&] {
    if (nb == 0) return;
    const int count = nb;
    nb = 0;  // a fault below leaves the batch empty
    strutForces(0, count);
    for (int k = 0; k < count; ++k) {  // in time order, so the first fault is reported
      checkStrutForces(k);
      if (causal_ && input_) tellCausal(k, modal.first_step + bat_row_[k]);
      if (bat_full_[k]) {
        xs_ = bat_x_.col(k);
        rhsWithStrutForces(k, xs_, &bat_piece_[static_cast<size_t>(k) * gears()], work_.k1, eval_.data());
        record(bat_row_[k], xs_, modal, gear);
      } else {
        for (int g = 0; g < gears(); ++g) gear.data(bat_row_[k], g) = bat_f_[k * gears() + g];
      }
    }
  };
  // A fault in a step or in a sample's strokes comes after the batched samples in time:
  // theirs, if any, is the one reported.
  try {
    for (int i = 0; i < rows; ++i, ++st.step) {
      const double tn = static_cast<double>(st.step) * dt_;
      // Step until the sample lies in [t0, t0 + h): at a kink the step that starts there.
      while (!(tn < st.t0 + st.h)) {
        if (causal_) flush();  // the step's samples, before the next step sees the input
        dopriStep(st);
        stale = true;
      }
      const bool full = st.step % sel.full == 0;
      if (!full && st.step % sel.strut != 0) continue;  // nothing asked of this sample
      const double h = st.h;
      if (stale) {
        denseCoefficients(st.x0, st.x, st.k, h);
        stale = false;
      }
      denseState((tn - st.t0) / h, xs_);
      // The strut forces of the sample into the batch. A full sample (the derivative and
      // every gear quantity recorded) keeps its state and the step's runway pieces for
      // the rest of the right-hand side, done with the batch.
      const int ng = gears();
      attachmentAt(tn);
      for (int g = 0; g < ng; ++g) kinematics(g, tn, xs_, bat_s_[nb * ng + g], bat_sd_[nb * ng + g]);
      if (causal_) {
        for (int g = 0; g < ng; ++g) bat_w_[nb * ng + g] = w_[g], bat_wd_[nb * ng + g] = wd_[g];
      }
      bat_t_[nb] = tn;
      bat_row_[nb] = i;
      bat_full_[nb] = full;
      if (full) {
        bat_x_.col(nb) = xs_;
        for (int g = 0; g < ng; ++g)
          bat_piece_[static_cast<size_t>(nb) * ng + g] = gearPosition(g, st.t0 + 0.5 * st.h);
      }
      if (++nb == kBatchSamples) flush();
    }
  } catch (const NumericalError&) {
    flush();
    throw;
  }
  flush();
}

}  // namespace taxidyn::timehist
