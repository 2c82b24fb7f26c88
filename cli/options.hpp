#pragma once
// Parsing helpers shared by the command-line tools (sph, sph-bench).
#include <cstdint>
#include <string>
#include <vector>

namespace sph::cli {

// "20000", "2e4", "1.6e7": an integral count; throws InvalidInput naming `what`.
std::int64_t parse_count(const std::string& text, const std::string& what);
// "5000,10000,20000" or ranges "1e4:1e6:x2" (geometric) and "1000:5000:+1000" (arithmetic),
// mixed by commas.
std::vector<std::int64_t> parse_count_list(const std::string& text, const std::string& what);
std::vector<std::string> split(const std::string& text, char sep);

}  // namespace sph::cli
