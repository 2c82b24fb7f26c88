#include "core/json_input.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <set>
#include <vector>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph {

using nlohmann::json;

json parse_json_text(std::string_view text) {
  // The parser itself is iterative; the callback sees every container open and close, so it
  // bounds the depth before anything recursive (dump, copies) meets the document, and it tracks
  // the keys of each open object. A non-object container gets an empty set that is never used.
  std::vector<std::set<std::string>> keys;
  auto callback = [&](int depth, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (depth >= kMaxJsonDepth) throw JsonRuleError(cat("nested deeper than ", kMaxJsonDepth, " levels"));
        keys.emplace_back();
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!keys.empty()) keys.pop_back();
        break;
      case json::parse_event_t::key:
        if (!keys.empty() && parsed.is_string() && !keys.back().insert(parsed.get<std::string>()).second)
          throw JsonRuleError(cat("the key '", text_excerpt(parsed.get<std::string>()), "' appears twice in one object"));
        break;
      case json::parse_event_t::value:
        break;
    }
    return true;
  };
  return json::parse(text.begin(), text.end(), callback);
}

std::string read_input_file(const std::filesystem::path& path, const std::string& what, std::uint64_t max_bytes) {
  // O_NONBLOCK: opening a FIFO for reading must not wait for a writer; fstat then tells what
  // was opened, so there is no window between a check and the open.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw InvalidInput(cat("cannot open ", what, " '", path.string(), "': ", std::strerror(errno)));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    throw InvalidInput(cat("cannot read ", what, " '", path.string(), "': ", std::strerror(errno)));
  if (!S_ISREG(st.st_mode))
    throw InvalidInput(cat(what, " '", path.string(), "' is not a regular file (",
                           S_ISDIR(st.st_mode)    ? "a directory"
                           : S_ISFIFO(st.st_mode) ? "a FIFO"
                           : S_ISCHR(st.st_mode)  ? "a character device"
                                                  : "a special file",
                           ")"));
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes)
    throw InvalidInput(cat(what, " '", path.string(), "' is ", st.st_size, " bytes, over the limit of ", max_bytes));
  std::string text;
  text.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InvalidInput(cat("cannot read ", what, " '", path.string(), "': ", std::strerror(errno)));
    if (n == 0) break;  // shrank meanwhile: what is there
    got += static_cast<std::size_t>(n);
  }
  text.resize(got);
  return text;
}

std::string text_excerpt(std::string_view text, std::size_t max_chars) {
  if (text.size() <= max_chars) return std::string(text);
  return cat(text.substr(0, max_chars), "... (", text.size(), " characters)");
}

std::string json_excerpt(const json& value, std::size_t max_chars) {
  // Containers are summarised without serialising them whole.
  if (value.is_array() && value.size() > max_chars) return cat("an array of ", value.size(), " values");
  if (value.is_object() && value.size() > max_chars) return cat("an object of ", value.size(), " members");
  // Replacing invalid UTF-8 (a raw --set value can hold any bytes) rather than throwing.
  return text_excerpt(value.dump(-1, ' ', false, json::error_handler_t::replace), max_chars);
}

}  // namespace sph
