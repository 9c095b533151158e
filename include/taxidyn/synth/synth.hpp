#pragma once
// Exact windowed modal synthesis (architecture: "Exact windowed synthesis"): the
// linear response of m modes to input forces known at the samples, one window at a
// time, by the plain recurrence or by FFT convolution with a carried state.
#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "taxidyn/common/fftw.hpp"
#include "taxidyn/common/modal_equation.hpp"
#include "taxidyn/stream/chunk.hpp"
#include "taxidyn/synth/mode_recurrence.hpp"

namespace taxidyn::synth {

// Recurrence: every mode by its exact recurrence. Fft: every mode by FFT convolution of
// the window (the source's frequency-domain synthesis), the modes that decay within a
// window summed into transfer functions to the outputs. Split: those transfer functions
// too, the other (slow) modes by the recurrence: the same discrete system as either,
// at the recurrence's cost per slow mode (a per-mode FFT costs ~10 times more).
enum class Backend { Recurrence, Fft, Split };
const char* backendName(Backend b);  // "recurrence" / "fft" / "split"

// The linear modes and how the inputs drive them.
struct SynthParams {
  Eigen::VectorXd omega;          // per mode [rad/time]
  Eigen::VectorXd zeta;           // per mode [-]
  Eigen::VectorXd gen_mass;       // per mode [mass]
  Eigen::MatrixXd participation;  // modes × inputs: f_j = Σ_i P_ji·u_i [force per input force]
  double dt = 0;                  // sample step [time]
  int window = 0;                 // samples per window, ≥ 1
  Backend backend = Backend::Recurrence;
  // Optional linear outputs y = Cq·q + Cv·q̇ + Ca·q̈ (outputs × modes). Given them, the
  // FFT and split backends sum the modes that decay within a window into transfer functions
  // from the inputs to the outputs: their cost per sample does not depend on their
  // number. Their response into the next window is carried as an overlap tail.
  Eigen::MatrixXd out_q, out_v, out_a;
};

// Spectral radius of the one-step transition below which a mode counts as decayed
// within a window: |λ|^L ≤ kDecayed (its impulse response and free response vanish
// to round-off within L samples).
inline constexpr double kDecayed = 1e-18;
// A mode of frequency ω and damping ζ decays within a window of `samples` steps of dt:
// |λ|^L = exp(−ζ·ω·dt·L) ≤ kDecayed. The FFT backend sums such modes into transfer
// functions; the backend choice counts the others (one test for both).
inline bool decaysWithin(double omega, double zeta, double dt, int samples) {
  return zeta > 0.0 && std::exp(-zeta * omega * dt * samples) <= kDecayed;
}

// Copyable checkpoint at a window boundary.
struct SynthState {
  long step = 0;      // index of the next sample to synthesize [-]
  Eigen::MatrixXd x;  // 2 × modes: [q; q̇] at sample step−1 (increments)
  Eigen::VectorXd f;  // modal force at sample step−1 [force]
  stream::RowMatrix tail;  // window × outputs: fast modes' response still to come
};

class Synth {
 public:
  explicit Synth(SynthParams p);
  Synth(const Synth&) = delete;
  Synth& operator=(const Synth&) = delete;

  int modes() const { return m_; }
  int inputs() const { return static_cast<int>(p_.participation.cols()); }
  SynthState initialState() const;  // at rest at sample 0
  const std::vector<ModeRecurrence>& recurrences() const { return rec_; }
  // Modes summed into the transfer functions (FFT or split backend with outputs); they have no
  // columns in `out` and their part of the outputs goes to `outputs`.
  const std::vector<int>& fastModes() const { return fast_; }
  // The modes carried as modal outputs (all but the fast ones), and the column of mode
  // j's q among them (its q̇ at outputModes() + column(j), q̈ at 2·outputModes() + …; −1
  // for a fast mode). Without fast modes column(j) = j.
  int outputModes() const { return ms_; }
  int column(int j) const { return col_[j]; }

  // `u`: input force increments (columns = inputs) for samples st.step … ; writes
  // `out` (columns q, q̇, q̈, each outputModes() wide, increments; at least that many
  // columns and rows) for the rows whose sample index
  // is a multiple of `every` (the others are not needed downstream: only their inputs
  // count), and the fast modes' part of the outputs into `outputs` (if there are fast
  // modes) for every row.
  void process(SynthState& st, const stream::Chunk& u, stream::Chunk& out,
               stream::Chunk* outputs = nullptr, int every = 1);

 private:
  void modalForces(const stream::Chunk& u);
  // The slow modes by their recurrence (every mode of the recurrence backend); returns
  // their forces at the window's last sample.
  const double* processRecurrence(SynthState& st, const stream::Chunk& u, stream::Chunk& out, int every);
  void inputSpectra(const stream::Chunk& u);  // uspec_ of the window's inputs
  void processFft(SynthState& st, const stream::Chunk& u, stream::Chunk& out);
  void processFast(SynthState& st, int rows, stream::Chunk& outputs);
  // Mode j's impulse response spectra of q and q̇, ÷ n_, into q and v (nc_ complex
  // each, interleaved).
  void impulseSpectra(int j, double* q, double* v);
  void accelerations(int rows, int every, stream::Chunk& out) const;  // rows every `every`
  void compactSlowModes();  // col_, ms_ and f_ from slow_

  SynthParams p_;
  int m_;
  std::vector<ModeRecurrence> rec_;
  ModalCoefficients eq_;          // the modal equation's coefficients
  ModalCoefficients eqc_;         // the same of the slow modes, by column
  stream::RowMatrix f_;           // the slow modes' forces: FFT: window × outputModes(); else 1 sample
  Eigen::MatrixXd xr_;            // slow modes × 2: the recurrence's running state (q, q̇)
  // The recurrence's step over the slow modes, in blocks of 4 columns: per block A00 A01
  // A10 A11 B0q B0v B1q B1v 1/M 2ζω ω² (4 each), and the participation (4 per input).
  std::vector<double> coef_, pb_;
  std::vector<double> pc_;        // inputs × slow modes by column, row-major participation
  // FFT and split backends: size n_ ≥ 2·window, spectra of the truncated impulse
  // responses (FFT: of the slow modes too).
  int n_ = 0;
  int nc_ = 0;                    // n_/2 + 1 complex bins
  // The buffers before the plans made on them (destroyed after them).
  FftwArray<double> rbuf_;        // n_ reals
  FftwArray<double> rbuf2_;       // n_ reals (impulseSpectra's q̇)
  FftwArray<fftw_complex> cbuf_;  // nc_ complex
  FftwPlan fwd_, inv_;
  std::vector<FftwArray<fftw_complex>> uspec_;  // per input, nc_ bins of its window spectrum
  std::vector<FftwArray<fftw_complex>> hq_, hv_;  // per mode, response spectra of q and q̇ (÷ n_); null for fast modes
  std::vector<int> fast_;                // modes in the transfer functions
  std::vector<char> is_fast_;            // per mode
  std::vector<int> slow_;                // the other modes, carried as modal outputs
  std::vector<int> col_;                 // per mode: its column among slow_, −1 if fast
  int ms_ = 0;                           // slow_.size()
  std::vector<FftwArray<fftw_complex>> tf_;  // per (output, input): Σ_fast transfer spectra
  int outputs_ = 0;
};

}  // namespace taxidyn::synth
