#pragma once
// Move-only owners of GL objects. They must be destroyed while their context is current (the
// backend makes it current in its destructor before its members go).
#include <utility>

#include "backend_opengl/gl.hpp"

namespace sph::gl {

template <class Deleter>
class Object {
 public:
  Object() = default;
  explicit Object(GLuint name) : name_(name) {}
  ~Object() { reset(); }
  Object(Object&& o) noexcept : name_(std::exchange(o.name_, 0)) {}
  Object& operator=(Object&& o) noexcept {
    if (this != &o) {
      reset();
      name_ = std::exchange(o.name_, 0);
    }
    return *this;
  }
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;

  GLuint get() const { return name_; }
  explicit operator bool() const { return name_ != 0; }
  void reset() {
    if (name_ != 0) Deleter{}(std::exchange(name_, 0));
  }

 private:
  GLuint name_ = 0;
};

struct BufferDeleter {
  void operator()(GLuint n) const { glDeleteBuffers(1, &n); }
};
struct ShaderDeleter {
  void operator()(GLuint n) const { glDeleteShader(n); }
};
struct ProgramDeleter {
  void operator()(GLuint n) const { glDeleteProgram(n); }
};
struct QueryDeleter {
  void operator()(GLuint n) const { glDeleteQueries(1, &n); }
};

using Buffer = Object<BufferDeleter>;
using Shader = Object<ShaderDeleter>;
using ProgramObject = Object<ProgramDeleter>;
using Query = Object<QueryDeleter>;

// A fence (GLsync is a pointer, not a name).
class Sync {
 public:
  Sync() = default;
  explicit Sync(GLsync s) : sync_(s) {}
  ~Sync() {
    if (sync_ != nullptr) glDeleteSync(sync_);
  }
  Sync(Sync&& o) noexcept : sync_(std::exchange(o.sync_, nullptr)) {}
  Sync& operator=(Sync&& o) noexcept {
    if (this != &o) {
      if (sync_ != nullptr) glDeleteSync(sync_);
      sync_ = std::exchange(o.sync_, nullptr);
    }
    return *this;
  }
  Sync(const Sync&) = delete;
  Sync& operator=(const Sync&) = delete;
  GLsync get() const { return sync_; }

 private:
  GLsync sync_ = nullptr;
};

}  // namespace sph::gl
