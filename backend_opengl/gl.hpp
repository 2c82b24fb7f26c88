#pragma once
// The one way this backend includes OpenGL: GLEW's declarations (entry points loaded at runtime
// by glewInit, see gl_loader.hpp). GLFW must not pull in its own GL header after this.
#include <GL/glew.h>
