// Counts calls of the global operator new while armed, for the tests that a steady
// state does not allocate:
//
//   taxidyn::testing::g_news = 0;
//   taxidyn::testing::g_count = true;
//   ... the code that must not allocate ...
//   taxidyn::testing::g_count = false;
//   EXPECT_EQ(taxidyn::testing::g_news.load(), 0);
//
// This file DEFINES the replacement global operator new and operator delete for the
// test executable; the test files read the counters through alloc_counts.hpp.
#include <cstddef>
#include <cstdlib>
#include <new>

#include "support/alloc_counts.hpp"

void* operator new(std::size_t n) {
  if (taxidyn::testing::g_count.load(std::memory_order_relaxed))
    taxidyn::testing::g_news.fetch_add(1, std::memory_order_relaxed);
  if (taxidyn::testing::g_fail_in.load(std::memory_order_relaxed) > 0 &&
      taxidyn::testing::g_fail_in.fetch_sub(1, std::memory_order_relaxed) == 1)
    throw std::bad_alloc();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// The nothrow form too (std::stable_sort's buffer): every new the program calls must
// pair with the deletes below.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (taxidyn::testing::g_count.load(std::memory_order_relaxed))
    taxidyn::testing::g_news.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
// The memory came from malloc above: GCC, seeing only the free, warns of a mismatch once
// these are inlined where operator new was called (-O1 builds).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
#pragma GCC diagnostic pop
