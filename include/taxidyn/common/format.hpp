#pragma once
// Shortest round-trip decimal formatting for numbers printed for machines.
#include <string>

namespace taxidyn {

// Writes the shortest decimal string that reads back as exactly `v` at p (at most 24
// characters, no terminator) and returns its end.
char* writeShortest(char* p, double v) noexcept;
// Appends it to out.
void appendShortest(std::string& out, double v);
// The same as a new string.
std::string shortest(double v);

}  // namespace taxidyn
