#include "bench/arguments.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/json_input.hpp"
#include "core/parse.hpp"

namespace sph::bench {

namespace {

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// Google Benchmark's spelling of booleans.
bool parse_bool(const std::string& flag, const std::string& given) {
  const std::string value = lower(given);
  if (value.empty() || value == "true" || value == "yes" || value == "1" || value == "t" || value == "y") return true;
  if (value == "false" || value == "no" || value == "0" || value == "f" || value == "n") return false;
  throw InvalidInput(cat(flag, ": '", value, "' is not true or false"));
}

// Google Benchmark answers a bad value of these with its usage text and exit code 0, as if all
// went well: sph-bench refuses them itself.
void check_choice(const std::string& arg, const std::string& flag, const std::vector<std::string>& known) {
  if (!starts_with(arg, flag + "=")) return;
  const std::string value = arg.substr(flag.size() + 1);
  if (std::find(known.begin(), known.end(), value) != known.end()) return;
  std::string list;
  for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
  throw InvalidInput(cat(flag, ": unknown value '", value, "' (known: ", list, ")"));
}

// Google Benchmark takes any number here, NaN and infinity included, and then never finishes
// (min_time nan), writes an empty file (repetitions 0) or fails inside (-1): refused up front,
// with the limits said. Seconds up to a day, repetitions up to a million.
void check_number(const std::string& arg, const std::string& flag, double lo, double hi, bool whole,
                  bool lo_open) {
  if (!starts_with(arg, flag + "=")) return;
  const std::string value = arg.substr(flag.size() + 1);
  double v = 0.0;
  try {
    v = parse_decimal(value, flag);
  } catch (const InvalidInput&) {
    throw InvalidInput(cat(flag, ": '", text_excerpt(value), "' is not a number"));
  }
  if ((whole && v != std::floor(v)) || v < lo || v > hi || (lo_open && v == lo))
    throw InvalidInput(cat(flag, ": '", text_excerpt(value), "' must be ", whole ? "a whole number " : "a number ",
                           lo_open ? "above " : "from ", lo, lo_open ? " up to " : " to ", hi));
}

void check_passed_through(const std::string& arg) {
  check_choice(arg, "--benchmark_format", {"console", "json", "csv"});
  check_choice(arg, "--benchmark_time_unit", {"ns", "us", "ms", "s"});
  check_number(arg, "--benchmark_repetitions", 1, 1e6, true, false);
  check_number(arg, "--benchmark_min_time", 0, 86400, false, true);
  check_number(arg, "--benchmark_min_warmup_time", 0, 86400, false, false);
  check_number(arg, "--v", 0, 1000, true, false);
}

}  // namespace

Arguments split_arguments(const std::vector<std::string>& args,
                          const std::function<std::optional<std::string>(const char*)>& getenv) {
  Arguments a;
  if (auto v = getenv("BENCHMARK_OUT")) a.out = *v;
  if (auto v = getenv("BENCHMARK_OUT_FORMAT")) a.out_format = *v;
  if (auto v = getenv("BENCHMARK_FILTER")) a.filter = *v;
  if (auto v = getenv("BENCHMARK_LIST_TESTS")) a.list_tests = parse_bool("BENCHMARK_LIST_TESTS", *v);
  if (auto v = getenv("BENCHMARK_FORMAT")) check_passed_through("--benchmark_format=" + *v);
  if (auto v = getenv("BENCHMARK_TIME_UNIT")) check_passed_through("--benchmark_time_unit=" + *v);
  for (const char* flag : {"benchmark_repetitions", "benchmark_min_time", "benchmark_min_warmup_time"}) {
    std::string env(flag);
    std::transform(env.begin(), env.end(), env.begin(), [](unsigned char c) { return std::toupper(c); });
    if (auto v = getenv(env.c_str())) {
      try {
        check_passed_through(cat("--", flag, "=", *v));
      } catch (const InvalidInput& e) {
        throw InvalidInput(cat(env, " (environment): ", e.what()));
      }
    }
  }
  const std::string program = args.empty() ? "sph-bench" : args.front();
  a.ours.push_back(program);
  a.benchmark.push_back(program);
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& arg = args[i];
    auto value_of = [&](const std::string& flag) -> std::optional<std::string> {
      if (arg == flag) throw InvalidInput(cat(flag, " takes its value after '=' (", flag, "=...)"));
      if (starts_with(arg, flag + "=")) return arg.substr(flag.size() + 1);
      return std::nullopt;
    };
    if (arg == "-h" || arg == "--help") {
      a.help = true;
    } else if (arg == "--version") {
      a.version = true;
    } else if (arg == "--benchmark_list_tests") {
      a.list_tests = true;
    } else if (starts_with(arg, "--benchmark_list_tests=")) {
      a.list_tests = parse_bool("--benchmark_list_tests", arg.substr(std::string("--benchmark_list_tests=").size()));
    } else if (auto out = value_of("--benchmark_out")) {
      a.out = *out;
    } else if (auto format = value_of("--benchmark_out_format")) {
      a.out_format = *format;
    } else if (auto filter = value_of("--benchmark_filter")) {
      a.filter = *filter;
    } else if (starts_with(arg, "--benchmark_") || starts_with(arg, "--v=")) {
      check_passed_through(arg);
      a.benchmark.push_back(arg);  // Google Benchmark reports the ones it does not know
    } else if (starts_with(arg, "--") && arg.size() > 3 && arg.back() == '=') {
      // "--counts=" is an empty value, as "--counts ''" is; CLI11 would call it missing.
      a.ours.push_back(arg.substr(0, arg.size() - 1));
      a.ours.emplace_back();
    } else {
      a.ours.push_back(arg);
    }
  }
  return a;
}

}  // namespace sph::bench
