#pragma once
// How the CPU code (the reference solver, metrics) sizes its OpenMP teams to the work.
#include <cstdint>

namespace sph {

// Loops over fewer particles than this run on one thread. A parallel region costs each thread a
// wake-up and a barrier; on a machine whose cores are busy with other work a thread that waits
// there for a core made small runs hundreds of times slower (N = 100: 0.2 ms a step alone,
// milliseconds to tens of milliseconds a step on a loaded 2-core machine; core/README.md), while
// at this size one thread does a loop in well under a millisecond.
inline constexpr std::int64_t kMinParallelParticles = 1024;

}  // namespace sph
