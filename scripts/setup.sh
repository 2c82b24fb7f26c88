#!/usr/bin/env bash
# Installs every Debian 12 package sph-bench needs to build, test, run and plot.
# Idempotent: when everything is present it prints nothing and touches nothing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools
  libgl1-mesa-dri libegl-dev libgl-dev libglew-dev libglfw3-dev
  glslang-tools glslang-dev spirv-tools
  libglm-dev libbenchmark-dev libbenchmark-tools nlohmann-json3-dev libgtest-dev
  libcli11-dev libstb-dev
  xvfb xauth python3 python3-matplotlib python3-numpy python3-scipy
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}" >&2
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
