#pragma once
// Shortest round-trip decimal text of a double, the same bytes as libstdc++'s
// std::to_chars(first, last, double), faster (engine/common/shortest.cpp).

namespace taxidyn {

// Writes the characters std::to_chars(p, p + 32, v) writes and returns their end; no
// terminator. That is the shortest digit string that reads back as `v` (the closest to
// `v` if several, ties to even), in %f or %e style, whichever is shorter (%f on a tie):
// "0.001", "123.456", "1e+22", "1.5e-07", "-0", "5e-324", "inf", "-nan".
//
// p must have 24 writable bytes: the text is at most 24 characters, and the bytes after
// it, up to p + 24, may be overwritten too (scratch). Nothing at or past p + 24 is.
char* writeShortest(char* p, double v) noexcept;

}  // namespace taxidyn
