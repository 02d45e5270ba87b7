find_package(GTest REQUIRED)
include(GoogleTest)

# --- benchmarks ---
add_subdirectory(bench)

# --- python weights reader test ---
# The numpy-only reader (python/cagebake_weights.py) against the real CLI. Runs with
# Debian's /usr/bin/python3, which has numpy (another python3 on PATH may not).
add_test(NAME python_weights_reader
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_weights_reader.py)
set_tests_properties(python_weights_reader PROPERTIES
  ENVIRONMENT "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;PYTHONPATH=${PROJECT_SOURCE_DIR}/python"
  LABELS python
  TIMEOUT 120)

# --- python module test ---
# The compiled `cagebake` module (python/CMakeLists.txt) against the real CLI; only when the
# module is built (not in sanitizer builds).
if(TARGET cagebake_python)
  add_test(NAME python_bindings
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_bindings.py)
  set_tests_properties(python_bindings PROPERTIES
    ENVIRONMENT "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;PYTHONPATH=$<TARGET_FILE_DIR:cagebake_python>:${PROJECT_SOURCE_DIR}/python"
    LABELS python
    TIMEOUT 120)
  # Locale independence of the module (tests/python/test_locale.py): a German host locale
  # changes no result and no byte. Exit 77 (reported as skipped) when de_DE.UTF-8 is missing.
  add_test(NAME python_locale
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_locale.py)
  set_tests_properties(python_locale PROPERTIES
    ENVIRONMENT "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;PYTHONPATH=$<TARGET_FILE_DIR:cagebake_python>:${PROJECT_SOURCE_DIR}/python"
    LABELS python
    SKIP_RETURN_CODE 77
    TIMEOUT 120)
endif()

# --- cagebake.bake and the closed-form binds from Python, against the CLI ---
if(TARGET cagebake_python)
  add_test(NAME python_bake
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_bake.py)
  set_tests_properties(python_bake PROPERTIES
    ENVIRONMENT "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;PYTHONPATH=$<TARGET_FILE_DIR:cagebake_python>:${PROJECT_SOURCE_DIR}/python"
    LABELS python
    TIMEOUT 120)
endif()

# --- unit tests ---
add_executable(cagebake_unit_tests
  unit/test_cages.cpp
  unit/quadrature.cpp
  unit/cage_model_test.cpp
  unit/mean_value_test.cpp
  unit/positive_mean_value_test.cpp
  unit/green_test.cpp
  unit/deformer_test.cpp
  unit/harmonic_solver_test.cpp
  unit/harmonic_bake_test.cpp
  unit/bake_file_test.cpp
  unit/runtime_test_bake.cpp
  unit/runtime_bake_file_test.cpp
  unit/runtime_binder_test.cpp
  unit/runtime_surface_test.cpp
  unit/runtime_surface_heldout_test.cpp
  unit/locale_test.cpp
  unit/posed_cage_test.cpp
  unit/influence_limit_test.cpp
  unit/adaptive_bake_file_test.cpp
  support/synthetic_adaptive_bake.cpp)
target_include_directories(cagebake_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(cagebake_unit_tests PRIVATE cagebake_bake cagebake_bake_vdb cagebake_runtime cagebake_grids
  cagebake_mesh_io GTest::gtest_main TBB::tbb)
# The verify library (docs/verify.md): checks, slices, pictures.
target_sources(cagebake_unit_tests PRIVATE unit/verify_checks_test.cpp unit/verify_adaptive_test.cpp)
target_link_libraries(cagebake_unit_tests PRIVATE cagebake_verify PNG::PNG)
# Held-out cages of the near-surface tests (runtime_surface_heldout_test.cpp).
target_compile_definitions(cagebake_unit_tests PRIVATE
  CAGEBAKE_SURFACE_CAGES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/bench/surface_cages")
# The QMVC Ogre of the positive mean value convergence test (positive_mean_value_test.cpp).
target_compile_definitions(cagebake_unit_tests PRIVATE CAGEBAKE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
gtest_discover_tests(cagebake_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# --- adaptive grid tests (docs/harmonic.md "Adaptive levels") ---
# The layout, composite operator and prolongations of bake/src (private headers); Eigen solves
# the small systems. Own executable so it builds without the rest of the unit tests. Label unit.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_executable(cagebake_adaptive_tests
  unit/adaptive_grid_test.cpp
  unit/sparse_input_test.cpp
  unit/sparse_handles_test.cpp
  unit/adaptive_test_support.cpp
  unit/test_cages.cpp)
target_include_directories(cagebake_adaptive_tests PRIVATE ${PROJECT_SOURCE_DIR}/bake/src ${CMAKE_CURRENT_SOURCE_DIR}/unit)
target_link_libraries(cagebake_adaptive_tests PRIVATE cagebake_bake cagebake_grids Eigen3::Eigen GTest::gtest_main TBB::tbb)
gtest_discover_tests(cagebake_adaptive_tests PROPERTIES LABELS unit TIMEOUT 120 DISCOVERY_TIMEOUT 60)

# --- composite solver tests ---
# The composite MGPCG over CSR (bake/src/composite_mgpcg.h) on its own Poisson hierarchies;
# a separate binary: it includes bake/src headers and Eigen. Label: unit.
add_executable(cagebake_composite_tests unit/composite_mgpcg_test.cpp unit/composite_poisson.cpp)
target_include_directories(cagebake_composite_tests PRIVATE ${PROJECT_SOURCE_DIR}/bake/src)
target_link_libraries(cagebake_composite_tests PRIVATE cagebake_bake Eigen3::Eigen GTest::gtest_main TBB::tbb)
gtest_discover_tests(cagebake_composite_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# --- CLI tests ---
# cagebake_cli_tests drives the real cagebake binary (exit codes, error messages, no files
# left behind on failure). Self-contained: owns only the target below. Label: cli.
file(GLOB CAGEBAKE_CLI_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp")
add_executable(cagebake_cli_tests ${CAGEBAKE_CLI_TEST_SOURCES})
target_link_libraries(cagebake_cli_tests PRIVATE cagebake_grids nlohmann_json::nlohmann_json GTest::gtest_main)
# The export tests read the .glb back with tinygltf and the point caches with the export library.
target_link_libraries(cagebake_cli_tests PRIVATE cagebake_export tinygltf)
# verify_bake_defects.cpp plants defects in bakes with OpenVDB (the verify tests).
target_link_libraries(cagebake_cli_tests PRIVATE cagebake_bake_file)
# cli_adaptive_test.cpp writes synthetic version-2 bakes (tests/support).
target_sources(cagebake_cli_tests PRIVATE support/synthetic_adaptive_bake.cpp)
target_include_directories(cagebake_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(cagebake_cli_tests PRIVATE
  CAGEBAKE_BIN="$<TARGET_FILE:cagebake>"
  CAGEBAKE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data"
  CAGEBAKE_BAD_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/data/bad")
add_dependencies(cagebake_cli_tests cagebake)
gtest_discover_tests(cagebake_cli_tests
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS cli TIMEOUT 120)
# --- end CLI tests ---

# --- export (docs/export.md): the Khronos glTF validator on cagebake export's files ---
# 0 errors and 0 warnings for K = 4 and 8, float / unorm8 / unorm16, with and without an
# animation: the Ogre (118 joints, from a bake at 40 that the fixture makes) and a 386-vertex
# cage (mean value). Skipped (exit 77, with the reason) without node, the validator
# (scripts/setup.sh installs it into tools/node/) or ../shared/data. ~4-10 s each under load.
set(CAGEBAKE_EXPORT_TEST_ENV "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;CAGEBAKE_GLTF_VALIDATOR_DIR=${PROJECT_SOURCE_DIR}/tools/node;CAGEBAKE_SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data")
add_test(NAME gltf_validator_prepare_ogre
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/export/test_gltf_validator.py prepare-ogre ${CMAKE_BINARY_DIR}/export_test)
set_tests_properties(gltf_validator_prepare_ogre PROPERTIES FIXTURES_SETUP export_ogre ENVIRONMENT "${CAGEBAKE_EXPORT_TEST_ENV}"
  LABELS export SKIP_RETURN_CODE 77 TIMEOUT 120)
foreach(k 4 8)
  add_test(NAME gltf_validator_ogre_k${k}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/export/test_gltf_validator.py ogre ${k} ${CMAKE_BINARY_DIR}/export_test)
  set_tests_properties(gltf_validator_ogre_k${k} PROPERTIES FIXTURES_REQUIRED export_ogre
    ENVIRONMENT "${CAGEBAKE_EXPORT_TEST_ENV}" LABELS export SKIP_RETURN_CODE 77 TIMEOUT 120)
  add_test(NAME gltf_validator_big_cage_k${k}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/export/test_gltf_validator.py big-cage ${k} ${CMAKE_BINARY_DIR}/export_test)
  set_tests_properties(gltf_validator_big_cage_k${k} PROPERTIES ENVIRONMENT "${CAGEBAKE_EXPORT_TEST_ENV}"
    LABELS export SKIP_RETURN_CODE 77 TIMEOUT 120)
endforeach()

# --- Blender add-on and players (docs/blender.md, docs/export.md): label blender ---
# Blender 3.4 headless (tests/blender/test_blender.py): the imported .glb, the add-on's live rig
# and the Mesh Cache modifier against cagebake deform; the add-on installed from its zip;
# three.js in headless Chromium renders the exported animation. Skipped (exit 77, with the
# reason) without blender / chromium / three (scripts/setup.sh) or ../shared/data. ~5-20 s each.
if(CAGEBAKE_SANITIZE OR CAGEBAKE_FUZZ)
  message(STATUS "cagebake: the blender tests are not registered in a sanitizer build (the Release build runs them)")
else()
set(CAGEBAKE_BLENDER_TEST_ENV "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;CAGEBAKE_SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data;CAGEBAKE_BLENDER_ADDON_DIR=${CAGEBAKE_BLENDER_DIR};CAGEBAKE_PYTHON_MODULE_DIR=${CAGEBAKE_PYTHON_MODULE_DIR};CAGEBAKE_NODE_DIR=${PROJECT_SOURCE_DIR}/tools/node;CAGEBAKE_ARTEFACTS=${CMAKE_BINARY_DIR}/artefacts")
set(blender_work ${CMAKE_BINARY_DIR}/blender_test)
add_test(NAME blender_prepare COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/blender/test_blender.py prepare ${blender_work})
set_tests_properties(blender_prepare PROPERTIES FIXTURES_SETUP blender_ogre)
foreach(t "gltf;4" "gltf;8" "live" "cache" "zip")
  string(REPLACE ";" "_k" name "blender_${t}")
  add_test(NAME ${name} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/blender/test_blender.py ${t} ${blender_work})
  if(NOT t STREQUAL "zip")
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED blender_ogre)
  endif()
endforeach()
add_test(NAME threejs_render COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/blender/render_threejs.py ${blender_work})
set_tests_properties(threejs_render PROPERTIES FIXTURES_REQUIRED blender_ogre)
set_tests_properties(blender_prepare blender_gltf_k4 blender_gltf_k8 blender_live blender_cache blender_zip threejs_render
  PROPERTIES ENVIRONMENT "${CAGEBAKE_BLENDER_TEST_ENV}" LABELS blender SKIP_RETURN_CODE 77 TIMEOUT 180)
endif()

# --- install + consumer project (docs/install.md) ---
# cmake --install into a scratch prefix, then tests/consumer (find_package(cagebake), runtime
# only) is configured, built and run on a small bake made by the built CLI (the fixture).
# Needs every installed target built (the default build). Label cli: ~10 s. Not in sanitizer
# builds: the consumer is a plain build, and instrumented libraries need the sanitizer runtime
# linked first (the plain Release build tests the install).
if(NOT CAGEBAKE_SANITIZE AND NOT CAGEBAKE_FUZZ)
  add_test(NAME install_consumer_bake
    COMMAND cagebake bake ${PROJECT_SOURCE_DIR}/examples/bar/bar_cage.obj -o ${CMAKE_BINARY_DIR}/consumer_bar24.vdb
      --resolution 24 --quiet)
  set_tests_properties(install_consumer_bake PROPERTIES FIXTURES_SETUP consumer_bake LABELS cli TIMEOUT 60)
  add_test(NAME install_consumer
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DWORK_DIR=${CMAKE_BINARY_DIR}/consumer_test/work
      -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBAKE=${CMAKE_BINARY_DIR}/consumer_bar24.vdb
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
  set_tests_properties(install_consumer PROPERTIES FIXTURES_REQUIRED consumer_bake LABELS cli TIMEOUT 180)
else()
  message(STATUS "cagebake: install_consumer not registered in a sanitizer build (the Release build runs it)")
endif()

# --- nightly bake tests (docs/nightly.md) ---
# Bakes every qmvc cage, the bar example and the synthetic cages at 128, verifies, binds and
# deforms each, and compares with tests/nightly/reference.json. Label nightly: not in CI
# (ctest -LE nightly); run with `ctest --test-dir build -L nightly` or scripts/nightly.sh.
add_test(NAME nightly_bakes
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/nightly/run_nightly.py
    --cagebake $<TARGET_FILE:cagebake> --synthetic --out ${CMAKE_BINARY_DIR}/nightly)
# 3600: with the adaptive rows it took 2114 s at load 30 (quiet: ~3 minutes CPU).
set_tests_properties(nightly_bakes PROPERTIES LABELS nightly TIMEOUT 3600)

# --- farm bakes (docs/farm.md): partial bakes, merge, plan, the Dask driver ---
foreach(mode splits uneven bad)
  add_test(NAME farm_merge_${mode} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/farm/test_merge.py ${mode})
  set_tests_properties(farm_merge_${mode} PROPERTIES
    ENVIRONMENT "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;CAGEBAKE_DATA=${PROJECT_SOURCE_DIR}/../shared/data"
    LABELS farm SKIP_RETURN_CODE 77 TIMEOUT 180)
endforeach()
# Adaptive (version 2) parts: icosphere at 24, 3 levels; 7-14 s each at load 5.
foreach(mode splits seven plan bad farm)
  add_test(NAME farm_merge_v2_${mode} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/farm/test_merge_adaptive.py ${mode})
  set_tests_properties(farm_merge_v2_${mode} PROPERTIES
    ENVIRONMENT "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>" LABELS farm SKIP_RETURN_CODE 77 TIMEOUT 180)
endforeach()
add_test(NAME farm_dask_cluster COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/farm/test_dask_cluster.py)
set_tests_properties(farm_dask_cluster PROPERTIES
  ENVIRONMENT "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;CAGEBAKE_DATA=${PROJECT_SOURCE_DIR}/../shared/data;PYTHONPATH=${PROJECT_SOURCE_DIR}/python"
  LABELS farm SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
# The bake's table section (runtime/src/bake_table.cpp): the test re-seals damaged sections with zlib's CRC-32.
target_sources(cagebake_unit_tests PRIVATE unit/runtime_bake_table_test.cpp)
target_link_libraries(cagebake_unit_tests PRIVATE ZLIB::ZLIB)

# --- positive mean value coordinates from Python and the CLI (tests/python/test_pmvc.py) ---
if(TARGET cagebake_python)
  add_test(NAME python_pmvc
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_pmvc.py)
  set_tests_properties(python_pmvc PROPERTIES
    ENVIRONMENT "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;PYTHONPATH=$<TARGET_FILE_DIR:cagebake_python>:${PROJECT_SOURCE_DIR}/python"
    LABELS python
    TIMEOUT 120)
endif()

# --- interior control handles of harmonic bakes (tests/python/test_handles.py, docs/handles.md) ---
# CLI always; the Python-module case skips (with its reason) when the module is not built. ~10 s.
set(CAGEBAKE_HANDLES_PYTHONPATH "${PROJECT_SOURCE_DIR}/python")
if(TARGET cagebake_python)
  set(CAGEBAKE_HANDLES_PYTHONPATH "$<TARGET_FILE_DIR:cagebake_python>:${PROJECT_SOURCE_DIR}/python")
endif()
add_test(NAME python_handles COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_handles.py)
set_tests_properties(python_handles PROPERTIES
  ENVIRONMENT "CAGEBAKE_BIN=$<TARGET_FILE:cagebake>;PYTHONPATH=${CAGEBAKE_HANDLES_PYTHONPATH}"
  LABELS python
  TIMEOUT 120)
