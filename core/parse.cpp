#include "core/parse.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/json_input.hpp"

namespace sph {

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

bool is_decimal(const std::string& text) {
  std::size_t i = 0;
  const auto digits = [&] {
    const std::size_t from = i;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i;
    return i - from;
  };
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
  std::size_t mantissa = digits();
  if (i < text.size() && text[i] == '.') {
    ++i;
    mantissa += digits();
  }
  if (mantissa == 0) return false;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
    if (digits() == 0) return false;
  }
  return i == text.size();
}

double parse_decimal(const std::string& text, const std::string& what) {
  if (text.empty()) throw InvalidInput(cat(what, ": empty value"));
  if (!is_decimal(text)) throw InvalidInput(cat(what, ": '", text_excerpt(text), "' is not a number"));
  errno = 0;
  const double v = std::strtod(text.c_str(), nullptr);
  // ERANGE: beyond double's range, or so small that it underflows.
  if (errno == ERANGE || !std::isfinite(v))
    throw InvalidInput(cat(what, ": '", text_excerpt(text), "' is out of range"));
  return v;
}

std::string decimal_error(const std::string& text, double lo, double hi) {
  if (!is_decimal(text)) return cat("'", text_excerpt(text), "' is not a number");
  errno = 0;
  const double v = std::strtod(text.c_str(), nullptr);
  if (errno == ERANGE || !std::isfinite(v) || v < lo || v > hi)
    return cat("'", text_excerpt(text), "' is outside [", lo, ", ", hi, "]");
  return {};
}

std::string integer_error(const std::string& text, long long lo, long long hi) {
  const std::size_t sign = !text.empty() && (text[0] == '-' || text[0] == '+') ? 1 : 0;
  const std::string body = text.substr(sign);
  if (body.empty() || body.size() > 18 || body.find_first_not_of("0123456789") != std::string::npos ||
      (body.size() > 1 && body[0] == '0'))
    return cat("'", text_excerpt(text), "' is not a whole number");
  const long long v = std::stoll(text);
  if (v < lo || v > hi) return cat("'", text_excerpt(text), "' is outside [", lo, ", ", hi, "]");
  return {};
}

std::string decimal_range(double lo, double hi) { return cat("NUMBER in [", lo, ", ", hi, "]"); }
std::string integer_range(long long lo, long long hi) { return cat("INTEGER in [", lo, ", ", hi, "]"); }

std::int64_t parse_count(const std::string& text, const std::string& what) {
  const double v = parse_decimal(text, what);
  if (v != std::floor(v)) throw InvalidInput(cat(what, ": '", text_excerpt(text), "' is not a whole number"));
  // From 2^53 on a double no longer holds every integer: the count might not be the one written.
  if (std::abs(v) >= 9007199254740992.0)
    throw InvalidInput(cat(what, ": '", text_excerpt(text), "' is too large (counts are exact up to 2^53 - 1 = 9007199254740991)"));
  return static_cast<std::int64_t>(v);
}

std::int64_t parse_positive_count(const std::string& text, const std::string& what) {
  const std::int64_t n = parse_count(text, what);
  if (n <= 0) throw InvalidInput(cat(what, " must be positive (got ", text_excerpt(text), ")"));
  return n;
}

std::vector<std::int64_t> parse_positive_count_list(const std::string& text, const std::string& what) {
  auto v = parse_count_list(text, what);
  for (const auto n : v)
    if (n <= 0) throw InvalidInput(cat(what, " must be positive (got ", n, ")"));
  return v;
}

std::vector<std::int64_t> parse_count_list(const std::string& text, const std::string& what) {
  std::vector<std::int64_t> out;
  if (text.empty()) throw InvalidInput(cat(what, ": empty list"));
  for (const auto& item : split(text, ',')) {
    if (item.empty()) throw InvalidInput(cat(what, ": empty entry in '", text_excerpt(text), "'"));
    const auto parts = split(item, ':');
    if (parts.size() == 1) {
      out.push_back(parse_count(item, what));
      continue;
    }
    if (parts.size() != 3 || parts[2].size() < 2 || (parts[2][0] != 'x' && parts[2][0] != '+'))
      throw InvalidInput(cat(what, ": '", item, "' is not a range (use first:last:xF or first:last:+D)"));
    const double first = static_cast<double>(parse_count(parts[0], what));
    const double last = static_cast<double>(parse_count(parts[1], what));
    const double step = parse_decimal(parts[2].substr(1), what);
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

}  // namespace sph
