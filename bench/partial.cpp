#include "bench/partial.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <system_error>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"

namespace sph::bench {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kPartialSchema = 1;

bool has_error(const std::vector<json>& runs) {
  return std::any_of(runs.begin(), runs.end(), [](const json& r) { return r.value("error_occurred", false); });
}

// The context keys that name a device: a resumed sweep must run on the same ones.
bool names_device(const std::string& key) {
  for (const char* suffix : {".api", ".api_version", ".device", ".driver"}) {
    const std::string s = suffix;
    if (key.size() > s.size() && key.compare(key.size() - s.size(), s.size(), s) == 0) return true;
  }
  return false;
}

std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : " ") + s;
  return out.empty() ? "(none)" : out;
}

}  // namespace

PartialResults::PartialResults(const fs::path& results, SweepIdentity identity, bool resume)
    : path_(results.string() + ".partial"), identity_(std::move(identity)) {
  std::error_code ec;
  if (!fs::exists(path_, ec)) return;
  const std::string where = path_.string();
  if (!resume)
    throw InvalidInput(cat("'", where, "' holds the finished benchmarks of an interrupted sweep: add --resume to ",
                           "continue it, or delete the file to start afresh"));
  std::ifstream in(path_, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  const json doc = json::parse(text.str(), nullptr, false);
  if (doc.is_discarded() || !doc.is_object() || !doc.contains("sph_bench_partial") || !doc.contains("benchmarks"))
    throw InvalidInput(cat("--resume: '", where, "' is not a partial results file of sph-bench"));
  const json& info = doc.at("sph_bench_partial");
  if (info.value("schema", 0) != kPartialSchema)
    throw InvalidInput(cat("--resume: '", where, "' was written by another version of sph-bench (schema ",
                           info.value("schema", 0), ")"));
  const auto planned = info.value("planned", std::vector<std::string>{});
  if (planned != identity_.planned)
    throw InvalidInput(cat("--resume: '", where, "' belongs to another sweep (", planned.size(),
                           " planned benchmarks there, ", identity_.planned.size(),
                           " here, or in another order): run the command that started it, or delete the file"));
  const auto flags = info.value("benchmark_flags", std::vector<std::string>{});
  if (flags != identity_.benchmark_flags)
    throw InvalidInput(cat("--resume: '", where, "' was measured with the Google Benchmark flags ", joined(flags),
                           ", this run has ", joined(identity_.benchmark_flags)));
  earlier_context_ = doc.value("context", json::object());
  // Entries in file order; an entry's runs share its name (run_name).
  std::map<std::string, std::vector<json>> found;
  for (const auto& run : doc.at("benchmarks")) found[run.value("run_name", std::string())].push_back(run);
  for (auto& [name, runs] : found) {
    if (std::find(planned.begin(), planned.end(), name) == planned.end() || has_error(runs)) continue;
    entries_[name] = std::move(runs);
    resumed_.insert(name);
  }
}

void PartialResults::set_context(const json& context) {
  if (!earlier_context_.is_null() && !earlier_context_.empty()) {
    for (const auto& [key, value] : context.items()) {
      if (!names_device(key)) continue;
      const json before = earlier_context_.value(key, json());
      if (before != value)
        throw Error(cat("--resume: the earlier entries in '", path_.string(), "' ran with ", key, " = ",
                        before.is_string() ? before.get<std::string>() : before.dump(), ", this run has ",
                        value.is_string() ? value.get<std::string>() : value.dump(),
                        ": results of two devices do not mix (delete the file to start afresh)"));
    }
  }
  context_ = context;
}

void PartialResults::add(const std::string& name, std::vector<json> runs) {
  entries_[name] = std::move(runs);
  write();
}

json PartialResults::document() const {
  json ctx = !context_.is_null() ? context_ : earlier_context_.is_null() ? json::object() : earlier_context_;
  if (!resumed_.empty())
    ctx["resumed_entries"] = cat(resumed_.size(), " of ", identity_.planned.size(), " from ", path_.filename().string(),
                                 " (started ", earlier_context_.value("date", std::string("?")), ", commit ",
                                 earlier_context_.value("git_commit", std::string("?")), ")");
  json benchmarks = json::array();
  for (const auto& name : identity_.planned)
    if (const auto it = entries_.find(name); it != entries_.end())
      for (const auto& run : it->second) benchmarks.push_back(run);
  return {{"context", ctx}, {"benchmarks", benchmarks}};
}

void PartialResults::write() const {
  json doc = document();
  // The earliest run's date and commit stay visible; this run's context is the current one.
  doc["sph_bench_partial"] = {{"schema", kPartialSchema},
                              {"planned", identity_.planned},
                              {"benchmark_flags", identity_.benchmark_flags},
                              {"finished", entries_.size()},
                              {"note", "finished entries of an unfinished sweep; the same command with --resume "
                                       "runs the rest"}};
  if (!earlier_context_.is_null() && !earlier_context_.empty()) doc["context"] = earlier_context_;
  write_json_atomically(path_, doc);
}

void PartialResults::remove() {
  std::error_code ec;
  fs::remove(path_, ec);
}

}  // namespace sph::bench
