# CTest driver (tests/CMakeLists.txt, install_consumer): cmake -P this file with
#   -DBUILD_DIR=<cagebake build> -DWORK_DIR=<scratch> -DSOURCE_DIR=<checkout> -DBAKE=<bake.vdb>
# 1. cmake --install BUILD_DIR --prefix WORK_DIR/prefix (everything: CLI, libraries, headers,
#    package, Python module, docs);
# 2. every installed header includes only installed cagebake headers;
# 3. configures and builds tests/consumer against the prefix with find_package(cagebake);
# 4. its link line holds no baker dependency (OpenMesh, CLI11, Eigen, cagebake_bake);
# 5. runs it on BAKE (open, bind, deform), and runs the installed CLI and Python module.
cmake_minimum_required(VERSION 3.18)
foreach(var BUILD_DIR WORK_DIR SOURCE_DIR BAKE)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_consumer_test.cmake: -D${var}=... is required")
  endif()
endforeach()
set(prefix "${WORK_DIR}/prefix")
file(REMOVE_RECURSE "${WORK_DIR}")

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

run("cmake --install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
foreach(f bin/cagebake lib/cmake/cagebake/cagebakeConfig.cmake lib/cmake/cagebake/cagebakeTargets.cmake
          include/cagebake/runtime/binder.h share/doc/cagebake/README.md share/doc/cagebake/docs/install.md)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "not installed: ${prefix}/${f}")
  endif()
endforeach()

# 2. Public headers include only public headers (src/ stays private).
file(GLOB_RECURSE headers RELATIVE "${prefix}/include" "${prefix}/include/*.h")
list(LENGTH headers header_count)
if(header_count LESS 20)
  message(FATAL_ERROR "only ${header_count} headers installed under ${prefix}/include")
endif()
foreach(h IN LISTS headers)
  file(STRINGS "${prefix}/include/${h}" lines REGEX "^#include \"")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" inc "${line}")
    if(NOT EXISTS "${prefix}/include/${inc}")
      message(FATAL_ERROR "installed header ${h} includes \"${inc}\", which is not installed")
    endif()
  endforeach()
endforeach()

# 3. The consumer project, built against the prefix only.
set(launcher "")
find_program(CCACHE ccache)
if(CCACHE)
  set(launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CCACHE})
endif()
run("configuring the consumer" ${CMAKE_COMMAND} -S "${SOURCE_DIR}/tests/consumer" -B "${WORK_DIR}/consumer"
    -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}" ${launcher})
run("building the consumer" ${CMAKE_COMMAND} --build "${WORK_DIR}/consumer")

# 4. The runtime's link line: the cagebake runtime, grids and bake file libraries, OpenVDB, TBB.
file(READ "${WORK_DIR}/consumer/CMakeFiles/consumer.dir/link.txt" link)
foreach(banned OpenMesh CLI11 Eigen libcagebake_bake. libcagebake_mesh_io. libcagebake_bind. libcagebake_verify.)
  string(FIND "${link}" "${banned}" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "the runtime's link line pulls in ${banned}:\n${link}")
  endif()
endforeach()
foreach(needed "${prefix}/lib" libcagebake_runtime. libcagebake_grids.)
  string(FIND "${link}" "${needed}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the consumer does not link ${needed} from the prefix:\n${link}")
  endif()
endforeach()

# 5. Run it, and the installed CLI and Python module.
run("the consumer" "${WORK_DIR}/consumer/consumer" "${BAKE}")
message(STATUS "${run_output}")
run("the installed CLI" "${prefix}/bin/cagebake" info "${BAKE}")
# Shared libraries: the installed CLI must load the prefix's, not the build tree's.
if(EXISTS "${prefix}/lib/libcagebake_grids.so")
  run("ldd" ldd "${prefix}/bin/cagebake")
  string(FIND "${run_output}" "${prefix}/bin/../lib/libcagebake_grids.so" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the installed CLI does not load the prefix's libraries:\n${run_output}")
  endif()
endif()
file(GLOB pythondir LIST_DIRECTORIES true "${prefix}/lib/python3*/site-packages")
if(pythondir AND EXISTS /usr/bin/python3)
  # (A script file: a semicolon in a CMake argument would split it.)
  file(WRITE "${WORK_DIR}/import_installed.py"
       "import sys\nimport cagebake\nimport cagebake_weights\nprint(cagebake.__file__, cagebake.open_bake(sys.argv[1]))\n")
  run("the installed Python module" ${CMAKE_COMMAND} -E env "PYTHONPATH=${pythondir}" /usr/bin/python3
      "${WORK_DIR}/import_installed.py" "${BAKE}")
  string(FIND "${run_output}" "${pythondir}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "python imported cagebake from elsewhere: ${run_output}")
  endif()
  message(STATUS "${run_output}")
else()
  message(STATUS "no Python module installed (not built here): skipped its check")
endif()
