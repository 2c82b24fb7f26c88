# sph_embed_spirv(OUT_VAR NAME <name> NAMESPACE <ns> MODULES symbol=file ... [OPTIMIZED] [DEPENDS files ...])
# Compiles each GLSL file of the calling folder with glslang into a SPIR-V 1.0 module, validates
# it with spirv-val for Vulkan 1.0 AND OpenGL 4.5 (the build fails on either), and embeds every
# module as `extern const std::uint32_t <symbol>[]` (+ `<symbol>_words`) in namespace <ns> of a
# generated <name>.cpp, whose path goes to OUT_VAR: executables carry their shaders and run from
# any directory or machine. Used for the compute kernels (kernels/) and the particle draw
# (kernels/draw/).
# OPTIMIZED: each module also goes through `spirv-opt -O` (SPIRV-Tools' performance passes, for
# the SPIR-V 1.0 universal environment, so neither API's rules shape it; specialization constants
# stay specialization constants), is validated for both APIs the same way and embedded as
# `<symbol>_optimized[]` (+ `<symbol>_optimized_words`) beside the plain one (the kernels'
# `spirv=optimized` tuning, kernels/README.md "SPIR-V forms").
set(SPH_EMBED_SPIRV_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/embed_spirv.cmake)

# spirv-opt ships with spirv-val in SPIRV-Tools-tools (the root CMakeLists.txt finds that package);
# its imported target is named with the namespace in some packagings and without in Debian's.
if(TARGET SPIRV-Tools-tools::spirv-opt)
  set(SPH_SPIRV_OPT SPIRV-Tools-tools::spirv-opt)
elseif(TARGET spirv-opt)
  set(SPH_SPIRV_OPT spirv-opt)
else()
  find_program(SPH_SPIRV_OPT spirv-opt REQUIRED)
endif()

function(sph_embed_spirv out_var)
  cmake_parse_arguments(A "OPTIMIZED" "NAME;NAMESPACE" "MODULES;DEPENDS" ${ARGN})
  set(modules)
  set(spv_files)
  foreach(entry IN LISTS A_MODULES)
    string(REPLACE "=" ";" parts "${entry}")
    list(GET parts 0 symbol)
    list(GET parts 1 file)
    set(src ${CMAKE_CURRENT_SOURCE_DIR}/${file})
    set(spv ${CMAKE_CURRENT_BINARY_DIR}/${symbol}.spv)
    add_custom_command(OUTPUT ${spv}
      COMMAND glslang::glslangValidator -V --target-env vulkan1.0 -I${CMAKE_CURRENT_SOURCE_DIR}
              -o ${spv} ${src}
      COMMAND spirv-val --target-env vulkan1.0 ${spv}
      COMMAND spirv-val --target-env opengl4.5 ${spv}
      DEPENDS ${src} ${A_DEPENDS}
      COMMENT "Compiling and validating ${file} (vulkan1.0 + opengl4.5)"
      VERBATIM)
    list(APPEND modules "${symbol}=${spv}")
    list(APPEND spv_files ${spv})
    if(A_OPTIMIZED)
      set(opt ${CMAKE_CURRENT_BINARY_DIR}/${symbol}_optimized.spv)
      add_custom_command(OUTPUT ${opt}
        COMMAND ${SPH_SPIRV_OPT} -O --target-env=spv1.0 -o ${opt} ${spv}
        COMMAND spirv-val --target-env vulkan1.0 ${opt}
        COMMAND spirv-val --target-env opengl4.5 ${opt}
        DEPENDS ${spv}
        COMMENT "Optimizing and validating ${symbol}.spv (spirv-opt -O; vulkan1.0 + opengl4.5)"
        VERBATIM)
      list(APPEND modules "${symbol}_optimized=${opt}")
      list(APPEND spv_files ${opt})
    endif()
  endforeach()
  set(embedded ${CMAKE_CURRENT_BINARY_DIR}/${A_NAME}.cpp)
  add_custom_command(OUTPUT ${embedded}
    COMMAND ${CMAKE_COMMAND} "-DMODULES=${modules}" -DOUTPUT=${embedded} -DNAMESPACE=${A_NAMESPACE}
            -P ${SPH_EMBED_SPIRV_SCRIPT}
    DEPENDS ${spv_files} ${SPH_EMBED_SPIRV_SCRIPT}
    COMMENT "Embedding SPIR-V (${A_NAME})"
    VERBATIM)
  set(${out_var} ${embedded} PARENT_SCOPE)
endfunction()
