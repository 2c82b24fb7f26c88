#pragma once
// cat(...): builds a message from pieces with operator<<, numbers printed in full precision.
#include <sstream>
#include <string>

namespace sph {

template <class... Args>
std::string cat(const Args&... args) {
  std::ostringstream s;
  s.precision(10);
  (s << ... << args);
  return s.str();
}

}  // namespace sph
