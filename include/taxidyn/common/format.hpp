#pragma once
// Shortest round-trip decimal formatting for numbers printed for machines.
#include <string>

#include "taxidyn/common/shortest.hpp"  // writeShortest(char*, double)

namespace taxidyn {

// Appends the shortest decimal string that reads back as exactly `v` (writeShortest).
void appendShortest(std::string& out, double v);
// The same as a new string.
std::string shortest(double v);

}  // namespace taxidyn
