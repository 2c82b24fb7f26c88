#pragma once
// sph-bench's command line: our flags choose the study; Google Benchmark's --benchmark_* flags
// pass through to it. Four of those sph-bench applies itself, with Google Benchmark's meaning,
// because they touch what only sph-bench knows: the output file (written atomically, see
// output.hpp), its format, the filter and the listing (both see our names, which differ from
// Google Benchmark's internal ones by the "/manual_time" suffix).
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace sph::bench {

struct Arguments {
  std::vector<std::string> ours;       // for CLI11, argv[0] first
  std::vector<std::string> benchmark;  // for benchmark::Initialize, argv[0] first
  std::string out;                     // --benchmark_out (empty: no file)
  std::string out_format = "json";     // --benchmark_out_format
  std::string filter;                  // --benchmark_filter (empty: all)
  bool list_tests = false;             // --benchmark_list_tests
  bool help = false;                   // -h / --help
  bool version = false;                // --version
};

// Reads `args` (argv[0] first). Like Google Benchmark, the four flags above default to the
// environment variables BENCHMARK_OUT, BENCHMARK_OUT_FORMAT, BENCHMARK_FILTER and
// BENCHMARK_LIST_TESTS. Throws InvalidInput for a malformed value of one of them.
Arguments split_arguments(const std::vector<std::string>& args,
                          const std::function<std::optional<std::string>(const char*)>& getenv);

}  // namespace sph::bench
