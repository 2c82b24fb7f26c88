#include "cli/options.hpp"

#include <cmath>
#include <cstdlib>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::cli {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

namespace {
double parse_number(const std::string& text, const std::string& what) {
  if (text.empty()) throw InvalidInput(cat(what, ": empty value"));
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v))
    throw InvalidInput(cat(what, ": '", text, "' is not a number"));
  return v;
}
}  // namespace

std::int64_t parse_count(const std::string& text, const std::string& what) {
  const double v = parse_number(text, what);
  if (v != std::floor(v)) throw InvalidInput(cat(what, ": '", text, "' is not a whole number"));
  if (std::abs(v) > 9.0e18) throw InvalidInput(cat(what, ": '", text, "' is out of range"));
  return static_cast<std::int64_t>(v);
}

std::vector<std::int64_t> parse_count_list(const std::string& text, const std::string& what) {
  std::vector<std::int64_t> out;
  if (text.empty()) throw InvalidInput(cat(what, ": empty list"));
  for (const auto& item : split(text, ',')) {
    if (item.empty()) throw InvalidInput(cat(what, ": empty entry in '", text, "'"));
    const auto parts = split(item, ':');
    if (parts.size() == 1) {
      out.push_back(parse_count(item, what));
      continue;
    }
    if (parts.size() != 3 || parts[2].size() < 2 || (parts[2][0] != 'x' && parts[2][0] != '+'))
      throw InvalidInput(cat(what, ": '", item, "' is not a range (use first:last:xF or first:last:+D)"));
    const double first = static_cast<double>(parse_count(parts[0], what));
    const double last = static_cast<double>(parse_count(parts[1], what));
    const double step = parse_number(parts[2].substr(1), what);
    const bool geometric = parts[2][0] == 'x';
    if ((geometric && !(step > 1.0)) || (!geometric && !(step > 0.0)) || last < first)
      throw InvalidInput(cat(what, ": range '", item, "' does not advance from first to last"));
    for (double v = first; v <= last * (1 + 1e-12); v = geometric ? v * step : v + step) {
      out.push_back(static_cast<std::int64_t>(std::llround(v)));
      if (out.size() > 10000) throw InvalidInput(cat(what, ": range '", item, "' has too many entries"));
    }
  }
  return out;
}

}  // namespace sph::cli
