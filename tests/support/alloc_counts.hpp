#pragma once
// The counters of the counting operator new (support/alloc_counter.cpp, which defines it
// for the test executable).
#include <atomic>

namespace taxidyn::testing {

inline std::atomic<bool> g_count{false};  // armed: count the calls of operator new
inline std::atomic<long> g_news{0};       // calls of operator new counted while armed
// > 0: the g_fail_in-th call of the throwing operator new from now on throws
// std::bad_alloc (once; the counter is then 0 again). For exception-safety tests.
inline std::atomic<long> g_fail_in{0};

}  // namespace taxidyn::testing
