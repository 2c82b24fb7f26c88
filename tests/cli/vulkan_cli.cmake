# Command-line behaviour of the Vulkan backend (lavapipe in CI); sph_cli_test is core_cli.cmake's.

# Without a driver the loader must not get far enough to print anything of its own.
set(no_vulkan_driver env VK_ICD_FILENAMES=/nonexistent/sph-no-icd.json VK_DRIVER_FILES=/nonexistent/sph-no-icd.json)

sph_cli_test(vulkan_run_paper_dam_break 0 "steps/s.*gpu_timestamps|gpu_timestamps.*steps/s"
  -- $<TARGET_FILE:sph> run --backend vulkan --preset paper --scene dam_break --particles 500 --steps 20)
sph_cli_test(vulkan_run_validated 0 "stable"
  -- $<TARGET_FILE:sph> run --backend vulkan --validate --preset physical --scene dam_break_3d --particles 300
     --steps 5 --neighbour brute_tiled)
sph_cli_test(vulkan_devices_lists_vulkan 0 "vulkan +\\[0\\] .*\\| vulkan [0-9]+\\.[0-9]+\\.[0-9]+ \\| driver "
  -- $<TARGET_FILE:sph> devices)
sph_cli_test(vulkan_no_device 1 "no Vulkan device"
  -- ${no_vulkan_driver} $<TARGET_FILE:sph> run --backend vulkan --particles 100 --steps 1)
sph_cli_test(vulkan_no_device_devices_listing 0 "vulkan +unavailable: no Vulkan device"
  -- ${no_vulkan_driver} $<TARGET_FILE:sph> devices)
sph_cli_test(vulkan_device_selector_matches_nothing 2 "no Vulkan device matches --device 'no-such-gpu'.*\\[0\\]"
  -- $<TARGET_FILE:sph> run --backend vulkan --device no-such-gpu --particles 100 --steps 1)
sph_cli_test(vulkan_workgroup_over_limit 1 "work-group size 4096 exceeds this device's limit"
  -- $<TARGET_FILE:sph> run --backend vulkan --wg 4096 --particles 100 --steps 1)
# VK_LAYER_PATH replaces the loader's search for explicit layers: the validation layer is gone.
sph_cli_test(vulkan_validation_layer_missing 1 "VK_LAYER_KHRONOS_validation is not installed"
  -- env VK_LAYER_PATH=/nonexistent/sph-no-layers $<TARGET_FILE:sph> run --backend vulkan --validate
     --particles 100 --steps 1)
