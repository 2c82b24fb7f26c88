#pragma once
// CLI11 checks for the options of `sph` that CLI11 converts itself (a double, an int): the number
// syntax of core/parse.hpp within [lo, hi]; integer() also refuses a fraction, an exponent and
// leading zeros (which CLI11 would read as octal).
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace sph::cli {

CLI::Validator decimal(double lo, double hi);
// A decimal within [lo, hi] or one of the words (e.g. "auto").
CLI::Validator word_or_decimal(std::vector<std::string> words, double lo, double hi);
CLI::Validator integer(long long lo, long long hi);

// The folder of --series (sph run, sph validate): refused in one line when it is stdout ('-') or
// an existing file; empty stays empty (no series).
std::string checked_series_dir(const std::string& dir);

}  // namespace sph::cli
