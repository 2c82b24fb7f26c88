#pragma once
// Parsing helpers shared by the command-line tools (sph, sph-bench).
#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace sph::cli {

// Every number on the command line has one syntax: an optional sign, digits, an optional
// fraction and exponent ("20000", "2e4", "-0.5", "1.6e7"), its value a finite double. No
// spaces, no hexadecimal ("0x10"), no inf or nan, no value beyond double's range ("1e309").
bool is_decimal(const std::string& text);
// A decimal number; throws InvalidInput naming `what`.
double parse_decimal(const std::string& text, const std::string& what);
// CLI11 checks for options CLI11 converts itself (a double, an int): the syntax above within
// [lo, hi]; integer() also refuses a fraction, an exponent and leading zeros (which CLI11 would
// read as octal).
CLI::Validator decimal(double lo, double hi);
CLI::Validator integer(long long lo, long long hi);
// "20000", "2e4", "1.6e7": an integral count; throws InvalidInput naming `what`.
std::int64_t parse_count(const std::string& text, const std::string& what);
// "5000,10000,20000" or ranges "1e4:1e6:x2" (geometric) and "1000:5000:+1000" (arithmetic),
// mixed by commas.
std::vector<std::int64_t> parse_count_list(const std::string& text, const std::string& what);
std::vector<std::string> split(const std::string& text, char sep);

}  // namespace sph::cli
