#pragma once
// The counters of alloc_counter.hpp without its operator new: for the other test files
// of an executable whose one alloc_counter.hpp includer defines the counting operator new
// (test_run: tests/run/hybrid_test.cpp).
#include <atomic>

namespace taxidyn::testing {

inline std::atomic<bool> g_count{false};  // armed: count the calls of operator new
inline std::atomic<long> g_news{0};       // calls of operator new counted while armed

}  // namespace taxidyn::testing
