#pragma once
// Errors that reach the user. The CLIs print what() as one line on stderr and exit with
// exit_code(): 2 when the request itself is invalid (a flag, a value, a scene file: something the
// user must change), 1 when a valid request could not be carried out (device, driver, I/O).
#include <stdexcept>
#include <string>

namespace sph {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  virtual int exit_code() const { return 1; }
};

// The request is invalid: unknown names, out-of-range numbers, malformed scene files.
class InvalidInput : public Error {
 public:
  using Error::Error;
  int exit_code() const override { return 2; }
};

// A valid request the device cannot run (work-group size over its limit, N over its memory).
class Unsupported : public Error {
 public:
  using Error::Error;
};

}  // namespace sph
