#version 450
// Zeroes 32-bit words: the OpenGL backend's fill pass with gl_clear=compute, in place of
// glClearNamedBufferSubData, which NVIDIA's GL driver ran many times slower than Vulkan's
// vkCmdFillBuffer runs the same clear (results/h200/README.md, section 1). The range to clear is
// bound at binding 0; the dispatch may have fewer threads than words (its group count is capped),
// so each thread strides.
layout(local_size_x = 256) in;
layout(std430, binding = 0) writeonly restrict buffer Target { uint words[]; };

void main() {
  const uint n = uint(words.length());
  const uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  for (uint i = gl_GlobalInvocationID.x; i < n; i += stride) words[i] = 0u;
}
