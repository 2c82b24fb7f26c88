# Sourced by every device call after .gl/prelude.sh. sph-bench links Debian's Google Benchmark
# (libbenchmark.so.1debian), which the GPU machine lacks (it has another build's
# libbenchmark.so.1): the Debian package, downloaded into .gl by prepare_libs.sh, is unpacked
# beside GLEW and GLFW, where prelude.sh's LD_LIBRARY_PATH already looks. A library still missing
# stops the call at once, in one line, instead of every part failing to start.
for f in .gl/libbenchmark1debian_*.deb; do [ -f "$f" ] && dpkg -x "$f" /opt/sphlibs; done
for exe in build-release/bench/sph-bench build-release/cli/sph; do
  if ldd "$exe" | grep -q "not found"; then
    echo "$exe cannot start here: $(ldd "$exe" | grep "not found" | tr -s ' \t\n' ' ')"
    exit 1
  fi
done
