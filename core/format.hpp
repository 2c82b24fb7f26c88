#pragma once
// String helpers: cat(...) builds a message from pieces with operator<<, numbers printed in full
// precision; lower() folds ASCII letters to lower case (case-insensitive name matching).
#include <sstream>
#include <string>
#include <string_view>

namespace sph {

template <class... Args>
std::string cat(const Args&... args) {
  std::ostringstream s;
  s.precision(10);
  (s << ... << args);
  return s.str();
}

inline std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

}  // namespace sph
