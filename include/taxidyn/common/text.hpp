#pragma once
// Small text helpers shared by the readers of configs, overrides and profiles.
#include <string_view>

namespace taxidyn {

// `s` without its leading and trailing characters that are in `blanks`; empty when it
// has no other character. A view into `s`: nothing is copied.
std::string_view trim(std::string_view s, std::string_view blanks);

}  // namespace taxidyn
