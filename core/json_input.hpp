#pragma once
// JSON from outside the program (scene files, --set values, sph-bench's partial files), read by
// one set of rules so that no input can crash or stall a command: the text comes from a regular
// file of bounded size, nesting is bounded, a key given twice in one object is an error rather
// than silently the last, and a value echoed in an error message is cut short.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace sph {

// Deepest nesting accepted (objects and arrays). A scene file needs 4 levels; nlohmann's own
// serialisation and copies recurse per level, so unbounded nesting ends in a stack overflow.
inline constexpr int kMaxJsonDepth = 64;
// Largest input file read (scene files, partial results): 1 GiB.
inline constexpr std::uint64_t kMaxInputFileBytes = std::uint64_t{1} << 30;

// Thrown by parse_json_text for a well-formed document that breaks one of the rules above
// (too deep, a duplicate key). Its what() is the reason, without position.
class JsonRuleError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// nlohmann::json::parse with the depth limit and the duplicate-key check. Throws
// nlohmann::json::parse_error / out_of_range for malformed text (as json::parse does), and
// JsonRuleError.
nlohmann::json parse_json_text(std::string_view text);

// The contents of `path`, which must be a regular file (after following symlinks) of at most
// `max_bytes`: a device such as /dev/zero would be read until memory runs out, a FIFO would
// block. `what` names the file in errors ("scene file"). Throws InvalidInput.
std::string read_input_file(const std::filesystem::path& path, const std::string& what,
                            std::uint64_t max_bytes = kMaxInputFileBytes);

// A value for an error message: its JSON text, cut to about `max_chars` with its full length
// said, so that a million-element array does not become a 2 MB line.
std::string json_excerpt(const nlohmann::json& value, std::size_t max_chars = 60);
// The same for text as the user wrote it.
std::string text_excerpt(std::string_view text, std::size_t max_chars = 60);

}  // namespace sph
