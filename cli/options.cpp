#include "cli/options.hpp"

#include "core/parse.hpp"

namespace sph::cli {

CLI::Validator decimal(double lo, double hi) {
  return CLI::Validator([lo, hi](std::string& text) { return decimal_error(text, lo, hi); }, decimal_range(lo, hi));
}

CLI::Validator integer(long long lo, long long hi) {
  return CLI::Validator([lo, hi](std::string& text) { return integer_error(text, lo, hi); }, integer_range(lo, hi));
}

}  // namespace sph::cli
