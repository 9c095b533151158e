#pragma once
// Motion of the gear attachments that the time history's own modes do not carry, added
// to theirs: the iterative hybrid's higher modes (synth::HigherModes), known from the
// synthesis in closed form wherever the integrator asks. The time history does not know
// where it comes from.

namespace taxidyn::timehist {

class AttachmentInput {
 public:
  virtual ~AttachmentInput() = default;
  // No later call of at() asks for a time before t [time].
  virtual void from(double t) = 0;
  // Displacement w[g] and velocity wd[g] increments (about the static state) at gear g's
  // attachment at time t, one per gear [length, length/time].
  virtual void at(double t, double* w, double* wd) = 0;
  // A causal time history's sample (TimeHistory::setCausal()): the strut forces at sample
  // `step`, one per gear [force], told in time order before the time history steps past
  // that sample, so that its later steps may see them; the last one told may be told
  // again (its forces made anew), replacing it.
  virtual void sampled(long step, const double* strut_force) {
    (void)step;
    (void)strut_force;
  }
};

}  // namespace taxidyn::timehist
