#pragma once
// CLI11 checks for the options of `sph` that CLI11 converts itself (a double, an int): the number
// syntax of core/parse.hpp within [lo, hi]; integer() also refuses a fraction, an exponent and
// leading zeros (which CLI11 would read as octal).
#include <CLI/CLI.hpp>

namespace sph::cli {

CLI::Validator decimal(double lo, double hi);
CLI::Validator integer(long long lo, long long hi);

}  // namespace sph::cli
