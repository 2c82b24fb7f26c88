# scripts/spirv_canonical.py (scripts/check_spec_off.sh's order-independent comparison) on
# hand-written disassemblies: reordered declarations compare equal, changed code does not.
add_test(NAME spirv.canonical
  COMMAND ${SPH_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/test_spirv_canonical.py)
