#include "taxidyn/common/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "taxidyn/common/error.hpp"

namespace taxidyn {

void writeFileAtomically(const std::string& path, std::initializer_list<std::string_view> parts, const std::string& what) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    for (std::string_view p : parts) f.write(p.data(), static_cast<std::streamsize>(p.size()));
    f.close();
    if (!f) {
      std::remove(tmp.c_str());
      throw IoError(path + ": cannot write " + what);
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot rename " + what + " into place: " + std::strerror(e));
  }
}

}  // namespace taxidyn
