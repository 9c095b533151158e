#pragma once
// The exact discrete response of one linear mode to a force that varies linearly
// between samples (first-order hold): the one mode recurrence of the engine.
#include <Eigen/Dense>

namespace taxidyn::synth {

// x_{n+1} = A·x_n + B0·f_n + B1·f_{n+1}, x = [q, q̇], for
// M·q̈ + 2ζωM·q̇ + ω²M·q = f(t), f linear on [t_n, t_{n+1}].
struct ModeRecurrence {
  Eigen::Matrix2d a;   // state transition over one step
  Eigen::Vector2d b0;  // weight of the force at the start of the step
  Eigen::Vector2d b1;  // weight of the force at the end of the step
};

// From the matrix exponential of the augmented system (accurate as ω·h → 0);
// rigid modes (ω = 0, ζ = 0) in closed form.
ModeRecurrence discretize(double omega, double zeta, double gen_mass, double h);

}  // namespace taxidyn::synth
