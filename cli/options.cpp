#include "cli/options.hpp"

#include "core/parse.hpp"

#include <filesystem>
#include <system_error>

#include "core/error.hpp"
#include "core/io.hpp"
#include "core/format.hpp"

namespace sph::cli {

CLI::Validator decimal(double lo, double hi) {
  return CLI::Validator([lo, hi](std::string& text) { return decimal_error(text, lo, hi); }, decimal_range(lo, hi));
}

CLI::Validator word_or_decimal(std::vector<std::string> words, double lo, double hi) {
  std::string names;
  for (const auto& w : words) names += w + "|";
  return CLI::Validator(
      [words, lo, hi](std::string& text) {
        for (const auto& w : words)
          if (text == w) return std::string();
        return decimal_error(text, lo, hi);
      },
      names + decimal_range(lo, hi));
}

CLI::Validator integer(long long lo, long long hi) {
  return CLI::Validator([lo, hi](std::string& text) { return integer_error(text, lo, hi); }, integer_range(lo, hi));
}

std::string checked_series_dir(const std::string& dir) {
  if (dir.empty()) return dir;
  if (is_standard_output(dir)) throw InvalidInput("--series is a folder, not stdout ('-')");
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw InvalidInput(cat("--series: ", dir, " exists and is not a folder"));
  return dir;
}

}  // namespace sph::cli
