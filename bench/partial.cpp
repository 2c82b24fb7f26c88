#include "bench/partial.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <system_error>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"
#include "core/json_input.hpp"

namespace sph::bench {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kPartialSchema = 1;

bool has_error(const std::vector<json>& runs) {
  return std::any_of(runs.begin(), runs.end(),
                     [](const json& r) { return r.contains("error_occurred") && r.at("error_occurred").get<bool>(); });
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

namespace {

// A field of the partial file with the wrong type is a damaged file, refused with its name.
[[noreturn]] void bad_field(const std::string& where, const std::string& field, const char* expected) {
  throw InvalidInput(cat("--resume: '", where, "' is damaged: field '", field, "' must be ", expected,
                         " (delete the file to start afresh)"));
}

std::vector<std::string> strings_of(const json& parent, const char* key, const std::string& where,
                                    const std::string& prefix) {
  if (!parent.contains(key)) return {};
  const json& v = parent.at(key);
  if (!v.is_array()) bad_field(where, prefix + key, "an array of strings");
  std::vector<std::string> out;
  for (const auto& item : v) {
    if (!item.is_string()) bad_field(where, prefix + key, "an array of strings");
    out.push_back(item.get<std::string>());
  }
  return out;
}

// Checks the types of every field this program reads from a partial file (the rest is Google
// Benchmark's and is copied as it is).
void check_partial(const json& doc, const std::string& where) {
  const json& info = doc.at("sph_bench_partial");
  if (!info.is_object()) bad_field(where, "sph_bench_partial", "an object");
  if (info.contains("schema") && !info.at("schema").is_number_integer())
    bad_field(where, "sph_bench_partial.schema", "an integer");
  (void)strings_of(info, "planned", where, "sph_bench_partial.");
  (void)strings_of(info, "benchmark_flags", where, "sph_bench_partial.");
  if (doc.contains("context")) {
    const json& ctx = doc.at("context");
    if (!ctx.is_object()) bad_field(where, "context", "an object");
    for (const char* key : {"date", "git_commit"})
      if (ctx.contains(key) && !ctx.at(key).is_string()) bad_field(where, cat("context.", key), "a string");
  }
  const json& benchmarks = doc.at("benchmarks");
  if (!benchmarks.is_array()) bad_field(where, "benchmarks", "an array of objects");
  for (std::size_t i = 0; i < benchmarks.size(); ++i) {
    const json& run = benchmarks[i];
    const std::string field = cat("benchmarks[", i, "]");
    if (!run.is_object()) bad_field(where, field, "an object");
    if (!run.contains("run_name") || !run.at("run_name").is_string()) bad_field(where, field + ".run_name", "a string");
    if (run.contains("error_occurred") && !run.at("error_occurred").is_boolean())
      bad_field(where, field + ".error_occurred", "true or false");
  }
}

}  // namespace

PartialResults::PartialResults(const fs::path& results, SweepIdentity identity, bool resume)
    : path_(results.string() + ".partial"), identity_(std::move(identity)) {
  // The partial file's name must fit beside the results file (".partial" makes it longer).
  check_writable(path_);
  struct stat st {};
  if (::lstat(path_.c_str(), &st) != 0) return;  // none: a fresh start
  const std::string where = path_.string();
  if (!resume)
    throw InvalidInput(cat("'", where, "' holds the finished benchmarks of an interrupted sweep: add --resume to ",
                           "continue it, or delete the file to start afresh"));
  const std::string text = read_input_file(path_, "--resume: the partial file");
  json doc;
  try {
    doc = parse_json_text(text);
  } catch (const std::exception&) {
    doc = json();
  }
  if (!doc.is_object() || !doc.contains("sph_bench_partial") || !doc.contains("benchmarks"))
    throw InvalidInput(cat("--resume: '", where, "' is not a partial results file of sph-bench"));
  check_partial(doc, where);
  const json& info = doc.at("sph_bench_partial");
  const int schema = info.contains("schema") ? info.at("schema").get<int>() : 0;
  if (schema != kPartialSchema)
    throw InvalidInput(cat("--resume: '", where, "' was written by another version of sph-bench (schema ", schema, ")"));
  const auto planned = strings_of(info, "planned", where, "sph_bench_partial.");
  if (planned != identity_.planned)
    throw InvalidInput(cat("--resume: '", where, "' belongs to another sweep (", planned.size(),
                           " planned benchmarks there, ", identity_.planned.size(),
                           " here, or in another order): run the command that started it, or delete the file"));
  const auto flags = strings_of(info, "benchmark_flags", where, "sph_bench_partial.");
  if (flags != identity_.benchmark_flags)
    throw InvalidInput(cat("--resume: '", where, "' was measured with the Google Benchmark flags ", joined(flags),
                           ", this run has ", joined(identity_.benchmark_flags)));
  earlier_context_ = doc.contains("context") ? doc.at("context") : json::object();
  // Entries in file order; an entry's runs (repetitions and aggregates) share its name (run_name).
  std::map<std::string, std::vector<json>> found;
  for (const auto& run : doc.at("benchmarks")) found[run.at("run_name").get<std::string>()].push_back(run);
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
                        before.is_string() ? text_excerpt(before.get<std::string>()) : json_excerpt(before),
                        ", this run has ", value.is_string() ? text_excerpt(value.get<std::string>()) : json_excerpt(value),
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
