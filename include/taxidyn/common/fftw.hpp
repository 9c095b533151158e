#pragma once
// Owners of FFTW's buffers and plans: freed however the owner's constructor ends
// (an allocation that throws half-way leaks nothing), never copied.

#include <fftw3.h>

#include <cstddef>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace taxidyn {

struct FftwFree {
  void operator()(void* p) const noexcept { fftw_free(p); }
};

// n elements of T from fftw_malloc (SIMD-aligned, as FFTW's plans expect).
template <class T>
using FftwArray = std::unique_ptr<T[], FftwFree>;

template <class T>
FftwArray<T> fftwArray(std::size_t n) {
  void* p = fftw_malloc(sizeof(T) * n);
  if (!p) throw std::bad_alloc();
  return FftwArray<T>(static_cast<T*>(p));
}

struct FftwPlanDestroy {
  void operator()(fftw_plan p) const noexcept { fftw_destroy_plan(p); }
};

using FftwPlan = std::unique_ptr<std::remove_pointer_t<fftw_plan>, FftwPlanDestroy>;

// A plan FFTW made, or an error naming what it was for (FFTW returns null when it
// cannot plan a transform).
inline FftwPlan fftwPlan(fftw_plan p, const char* what) {
  if (!p) throw std::runtime_error(std::string("FFTW could not plan the ") + what);
  return FftwPlan(p);
}

}  // namespace taxidyn
