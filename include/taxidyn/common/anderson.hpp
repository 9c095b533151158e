#pragma once
// Anderson acceleration of a fixed-point iteration x = G(x) (Anderson 1965; Walker & Ni,
// "Anderson acceleration for fixed-point iterations", SIAM J. Numer. Anal. 49, 2011;
// in partitioned fluid–structure coupling the same update is the interface
// quasi-Newton IQN-ILS): from the last few inputs x_j and images g_j = G(x_j), with
// residuals f_j = g_j − x_j, the next input is
//   x_{k+1} = g_k − ΔG·γ,  γ = argmin ‖W(f_k − ΔF·γ)‖₂,
// ΔF, ΔG the differences of consecutive residuals and images over the last `depth`
// iterations, W a diagonal weight (the norm the residual is judged in). For a linear
// contraction it is GMRES on (I − A)x = b: it converges in far fewer iterations than
// x_{k+1} = g_k, which a contraction ratio near 1 makes slow. The least squares is
// modified Gram–Schmidt on ΔF's columns, newest first; a column that is nearly a
// combination of the newer ones is left out (the problem's conditioning then stays
// bounded). Allocates only in the constructor.
#include <cstddef>
#include <vector>

namespace taxidyn {

class Anderson {
 public:
  // At most `capacity` unknowns, at most `depth` (≥ 1) differences kept.
  Anderson(int capacity, int depth);

  int size() const { return n_; }
  // A new fixed-point problem of n ≤ capacity unknowns, its residual judged with the
  // weights w (n entries > 0): the history forgotten. Throws std::invalid_argument
  // otherwise.
  void reset(int n, const double* w);

  // The iteration's step: x the last input, g = G(x) (n each); next (n, may alias g or
  // x) the next input. The first step after reset() is next = g. Does not allocate.
  void step(const double* x, const double* g, double* next);

 private:
  int cap_, n_ = 0, depth_;
  std::vector<double> w_;
  long k_ = 0;  // steps since reset
  // Ring of the last depth_ + 1 residuals (weighted) and images; slot of step j: j mod (depth_ + 1).
  std::vector<double> f_, g_;
  std::vector<double> q_, r_, gamma_, rhs_;  // QR of ΔF (n × depth, depth × depth), scratch
  std::vector<int> used_;                    // the ΔF columns kept, newest first
  double* fSlot(long j) { return f_.data() + static_cast<std::size_t>(j % (depth_ + 1)) * n_; }
  double* gSlot(long j) { return g_.data() + static_cast<std::size_t>(j % (depth_ + 1)) * n_; }
};

}  // namespace taxidyn
