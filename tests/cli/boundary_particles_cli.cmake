# The boundary-particle wall models (--set wall_model=boundary_free_slip|boundary_no_slip): the
# CPU reference runs them and records the model in the results; a GPU backend refuses them in one
# line with exit code 1 (unsupported on this backend) and writes no results file.
set(sph $<TARGET_FILE:sph>)
set(bp_out ${CMAKE_CURRENT_BINARY_DIR}/boundary_particles_cli)
file(MAKE_DIRECTORY ${bp_out})
set(bp_run run --preset physical --scene dam_break --particles 500 --steps 2)
list(JOIN bp_run " " bp_run_words)
add_test(NAME cli.boundary_particles.cpu_runs COMMAND ${SPH_EXPECT} 0 "\"wall_model\": \"boundary_no_slip\""
  -- sh -c "${sph} ${bp_run_words} --backend cpu --set wall_model=boundary_no_slip --json - 2>/dev/null")
foreach(api vulkan opengl)
  add_test(NAME cli.boundary_particles.${api}_refuses COMMAND ${SPH_EXPECT} 1
    "wall_model=boundary_free_slip runs on the cpu backend only" --no-file ${bp_out}/${api}.json
    -- ${sph} ${bp_run} --backend ${api} --set wall_model=boundary_free_slip --json ${bp_out}/${api}.json)
endforeach()
