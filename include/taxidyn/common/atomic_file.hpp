#pragma once
// A file written completely or not at all: its bytes go to a temporary beside it
// (`path`.tmp.<pid>), which is renamed into place only once closed without error; a
// reader sees the old file or the whole new one, never a part.
#include <initializer_list>
#include <string>
#include <string_view>

namespace taxidyn {

// Writes the `parts` one after the other to `path`. Throws IoError naming `path` and
// `what` ("the checkpoint", "the summary", ...); the temporary is removed.
void writeFileAtomically(const std::string& path, std::initializer_list<std::string_view> parts, const std::string& what);

}  // namespace taxidyn
