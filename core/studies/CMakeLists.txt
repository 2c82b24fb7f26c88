# The validation studies behind `sph validate` (issue 7): backend-neutral, built on the Backend
# interface, the CPU reference and the metrics; the CLI and the tests link it.
add_library(sph_studies STATIC
  agreement.cpp
  cost.cpp
  dam_break.cpp
  hydrostatic.cpp
  run.cpp
  stability.cpp)
target_link_libraries(sph_studies PUBLIC sph_core PRIVATE sph_warnings)
