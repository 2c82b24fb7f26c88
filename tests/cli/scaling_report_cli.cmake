# scripts/scaling_report.py (neighbour-mode, work-group and cost-growth tables) on a synthetic
# file whose medians, ratios and slopes the test computes itself.
add_test(NAME report.scaling
  COMMAND ${SPH_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/test_scaling_report.py)
