# backend_vulkan: see README
