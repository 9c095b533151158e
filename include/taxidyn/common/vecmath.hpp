#pragma once
// Elementwise pow, tanh and a damped phasor (expCosSin) over arrays, written so the
// compiler vectorizes them (SSE2, or AVX2 where the processor has it): the two
// transcendental functions of the strut (air spring, seal friction), which the time
// history evaluates ~150,000 times in the reference run (libm's scalar calls cost ~20 ns
// each there, a third of the engine), and the modes' phasors of the iterative hybrid.
//
// Every lane computes the same IEEE operations in the same order (no FMA contraction,
// no reassociation), so a value does not depend on the batch it is in, its position in
// it, or the instruction set chosen at run time: the scalar forms below are batches of
// one and give the same bits.
//
// Accuracy (tests/common/vecmath_test.cpp): pow within (4 + |y·ln x|) ulp of the exact
// value, the log's rounding carried through exp; within 4 ulp on the air spring's range
// (x = V0/(V0 − A·s) ≤ 6, y = n ≤ 1.4); libm's is 0.5–1 ulp. tanh within 3 ulp, odd to
// the bit. Outside pow's fast path (x not positive and normal, |y·ln x| > 700, input not
// finite) the element is computed by std::pow.
//
// expCosSin (the iterative hybrid's exact response inside a sample interval, a thousand
// modes at every right-hand side of a fine model): the exp as pow's, sin and cos by
// fdlibm's kernels after a three-part Cody–Waite reduction by π/2; within 2·2^-52·e^a
// of the exact value for |a| ≤ 708 and |b| ≤ 2^19; outside that, libm's.

#include <cstdint>

namespace taxidyn::vm {

// ⌊x⌋ for finite |x| < 2^62, inline: std::floor is a call here (the baseline instruction
// set has no rounding instruction; libm picks one at load time), and the sample interval
// and the profile's grid interval are found by it at every right-hand side.
inline std::int64_t floorIndex(double x) {
  const auto i = static_cast<std::int64_t>(x);  // toward zero
  return i - (static_cast<double>(i) > x ? 1 : 0);
}

// out[i] = x[i]^y[i], i < n. out must not overlap x or y.
void pow(const double* x, const double* y, double* out, int n);
// out[i] = tanh(x[i]), i < n. out must not overlap x.
void tanh(const double* x, double* out, int n);
// c[i] = e^{a[i]}·cos b[i], s[i] = e^{a[i]}·sin b[i], i < n: a damped mode's phasor.
// c, s must not overlap a or b.
void expCosSin(const double* a, const double* b, double* c, double* s, int n);

inline double pow(double x, double y) {
  double r;
  pow(&x, &y, &r, 1);
  return r;
}
inline double tanh(double x) {
  double r;
  tanh(&x, &r, 1);
  return r;
}

}  // namespace taxidyn::vm
