// The OpenMP wait policy of our executables: passive unless the user chose one.
//
// With libgomp's default policy a thread that reaches the end of a parallel region spins for
// about 3 ms before it sleeps. The cpu backend runs several short regions a step; on a machine
// whose cores are busy with other work the spinning threads take the cores that the thread still
// computing needs, and a small run (N = 100) became hundreds of times slower (core/README.md,
// "OpenMP wait policy"). A passive policy puts waiting threads to sleep at once.
//
// libgomp reads OMP_WAIT_POLICY once, in its own initialiser, which runs before any constructor
// of the executable and before main(); there is no call to change the policy afterwards. An
// executable's .preinit_array runs before the initialisers of every shared library, so the
// variable is set there. This object is linked into the executables only (a shared library's
// .preinit_array is not run).
#include <cstdlib>

namespace {

void passive_omp_wait_policy_unless_set(int, char**, char**) {
  setenv("OMP_WAIT_POLICY", "passive", /*overwrite=*/0);
}

// NOLINTNEXTLINE: the ELF start-up array takes plain function pointers.
[[gnu::section(".preinit_array"), gnu::used]] void (*const preinit_omp_wait_policy)(int, char**, char**) =
    &passive_omp_wait_policy_unless_set;

}  // namespace
