#pragma once
// The one syntax of numbers, counts and lists in text that a user typed (the command lines of
// sph and sph-bench; sph-bench's Google Benchmark flags), so every application reads them alike.
#include <cstdint>
#include <string>
#include <vector>

namespace sph {

// Every number has one syntax: an optional sign, digits, an optional fraction and exponent
// ("20000", "2e4", "-0.5", "1.6e7"), its value a finite double. No spaces, no hexadecimal
// ("0x10"), no inf or nan, no value beyond double's range ("1e309").
bool is_decimal(const std::string& text);
// A decimal number; throws InvalidInput naming `what`.
double parse_decimal(const std::string& text, const std::string& what);
// "20000", "2e4", "1.6e7": an integral count; throws InvalidInput naming `what`.
std::int64_t parse_count(const std::string& text, const std::string& what);
// "5000,10000,20000" or ranges "1e4:1e6:x2" (geometric) and "1000:5000:+1000" (arithmetic),
// mixed by commas.
std::vector<std::int64_t> parse_count_list(const std::string& text, const std::string& what);
// The same, each count also > 0 ("what must be positive (got 0)").
std::int64_t parse_positive_count(const std::string& text, const std::string& what);
std::vector<std::int64_t> parse_positive_count_list(const std::string& text, const std::string& what);
// The pieces between the separators ("a,,b" -> "a", "", "b"; "" -> one empty piece).
std::vector<std::string> split(const std::string& text, char sep);

// The checks of numeric options that a command-line parser converts itself (CLI11 validators
// are built from these in cli/options.hpp and bench/main.cpp): an empty string when `text` is a
// number of the syntax above within [lo, hi], else why not. integer_error also refuses a
// fraction, an exponent and leading zeros (which CLI11 would read as octal).
std::string decimal_error(const std::string& text, double lo, double hi);
std::string integer_error(const std::string& text, long long lo, long long hi);
// How such an option's value is described in the help: "NUMBER in [lo, hi]", "INTEGER in [lo, hi]".
std::string decimal_range(double lo, double hi);
std::string integer_range(long long lo, long long hi);

}  // namespace sph
