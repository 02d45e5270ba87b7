# Closed-form coordinates benchmark (conventions.md "Benchmarks"): built by default, not
# registered with ctest, not run by CI. Run: build/bin/cagebake_bench_closed_form [DATA_DIR] [--repeat N]
add_executable(cagebake_bench_closed_form
  closed_form_bench.cpp
  baseline_mvc.cpp
  baseline_green.cpp)
target_link_libraries(cagebake_bench_closed_form PRIVATE cagebake_bake cagebake_mesh_io TBB::tbb)
target_compile_definitions(cagebake_bench_closed_form PRIVATE
  CAGEBAKE_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data/qmvc"
  CAGEBAKE_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

# Harmonic bake benchmark (conventions.md "Benchmarks"): built by default, not registered with
# ctest, not run by CI. Runs the real CLI as a subprocess for the bake rows and, in process, our
# MGPCG against OpenVDB's PCG (openvdb_poisson_baseline.cpp, the only OpenVDB translation unit)
# and Joshi's Jacobi iteration on the same grid. Run: build/bin/cagebake_bench_harmonic [--quick]
add_executable(cagebake_bench_harmonic
  harmonic_bench.cpp
  openvdb_poisson_baseline.cpp)
target_link_libraries(cagebake_bench_harmonic PRIVATE cagebake_bake cagebake_mesh_io OpenVDB::openvdb TBB::tbb
  nlohmann_json::nlohmann_json)
target_compile_definitions(cagebake_bench_harmonic PRIVATE
  CAGEBAKE_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
  CAGEBAKE_BIN="$<TARGET_FILE:cagebake>"
  CAGEBAKE_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
add_dependencies(cagebake_bench_harmonic cagebake)

# Harmonic runtime benchmark (conventions.md "Benchmarks"): built by default, not registered
# with ctest, not run by CI. Bakes the four QMVC cages with the CLI once (kept in
# build/bench-bakes), binds and deforms each model, and measures the naive baseline
# (runtime_baseline.cpp, the only OpenVDB translation unit) in the same run.
# Run: build/bin/cagebake_bench_runtime [--repeat N] [--max-influences K]
add_executable(cagebake_bench_runtime
  runtime_bench.cpp
  runtime_baseline.cpp)
target_link_libraries(cagebake_bench_runtime PRIVATE cagebake_runtime cagebake_mesh_io TBB::tbb)
target_compile_definitions(cagebake_bench_runtime PRIVATE
  CAGEBAKE_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data/qmvc"
  CAGEBAKE_BENCH_BAKE_DIR="${CMAKE_BINARY_DIR}/bench-bakes"
  CAGEBAKE_BIN="$<TARGET_FILE:cagebake>"
  CAGEBAKE_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
add_dependencies(cagebake_bench_runtime cagebake)

# Walk-on-spheres reference for harmonic coordinates at a few points (docs/bake.md "Accuracy"):
# built by default, not registered with ctest, not run by CI.
# Run: build/bin/cagebake_wos CAGE X,Y,Z [X,Y,Z ...] [--walks N] [--epsilon E]
add_executable(cagebake_wos harmonic_wos.cpp)
target_link_libraries(cagebake_wos PRIVATE cagebake_mesh_io TBB::tbb nlohmann_json::nlohmann_json)

# Mesh reading benchmark (docs/formats.md "Reading speed"): built by default, not registered with
# ctest, not run by CI. readMesh on Ogre.obj and on the big grid meshes that make_big_mesh.py
# writes (build/bench-meshes), against OpenMesh's reader measured in the same run.
# Run: /usr/bin/python3 tests/bench/make_big_mesh.py build/bench-meshes && build/bin/cagebake_bench_mesh_read
add_executable(cagebake_bench_mesh_read mesh_read_bench.cpp)
target_link_libraries(cagebake_bench_mesh_read PRIVATE cagebake_mesh_io OpenMeshCore)
target_compile_definitions(cagebake_bench_mesh_read PRIVATE
  CAGEBAKE_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data/qmvc"
  CAGEBAKE_BENCH_MESH_DIR="${CMAKE_BINARY_DIR}/bench-meshes"
  CAGEBAKE_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

# Harmonic weights near the cage (docs/runtime.md "Near the surface"): built by default, not
# registered with ctest, not run by CI. Bakes the four QMVC cages (or the cages given, e.g. the
# held-out tests/bench/surface_cages/*.obj from make_surface_cages.py) at 64 and 128 with the CLI
# once (kept in build/bench-bakes), measures the hat error on the faces (against plain trilinear
# sampling and mean value coordinates), min w, partition of unity, linear precision and the
# change across convex edges' medial surfaces, and the bind time of the four models.
# Run: build/bin/cagebake_bench_surface [--points N] [CAGE ...]
# The thin comb against walk on spheres: python3 tests/bench/surface_thin_reference.py build
add_executable(cagebake_bench_surface surface_bench.cpp)
target_link_libraries(cagebake_bench_surface PRIVATE cagebake_runtime cagebake_bind cagebake_mesh_io TBB::tbb)
target_include_directories(cagebake_bench_surface PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../unit)
target_compile_definitions(cagebake_bench_surface PRIVATE
  CAGEBAKE_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data/qmvc"
  CAGEBAKE_BENCH_BAKE_DIR="${CMAKE_BINARY_DIR}/bench-bakes"
  CAGEBAKE_BIN="$<TARGET_FILE:cagebake>")
add_dependencies(cagebake_bench_surface cagebake)

# Adaptive layout benchmark (docs/harmonic.md "Adaptive levels"): built by default, not
# registered with ctest. Unknowns per level, phase seconds, peak RSS of the adaptive layout,
# composite system and prolongations. Run: build/bin/cagebake_bench_adaptive CAGE.obj 64 128 ...
add_executable(cagebake_bench_adaptive adaptive_layout_bench.cpp)
target_include_directories(cagebake_bench_adaptive PRIVATE ${PROJECT_SOURCE_DIR}/bake/src)
target_link_libraries(cagebake_bench_adaptive PRIVATE cagebake_bake cagebake_mesh_io TBB::tbb)

# Accuracy per unknown of the adaptive layout's band and level widths (docs/harmonic.md "Adaptive
# levels"): a harmonic cubic on a sphere, Eigen CG. Run: build/bin/cagebake_bench_adaptive_accuracy [n] [levels]
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_executable(cagebake_bench_adaptive_accuracy adaptive_accuracy_bench.cpp ${PROJECT_SOURCE_DIR}/tests/unit/adaptive_test_support.cpp)
target_include_directories(cagebake_bench_adaptive_accuracy PRIVATE ${PROJECT_SOURCE_DIR}/bake/src ${PROJECT_SOURCE_DIR}/tests/unit)
target_link_libraries(cagebake_bench_adaptive_accuracy PRIVATE cagebake_bake Eigen3::Eigen TBB::tbb)

# Composite MGPCG benchmark (docs/harmonic.md "Composite solver"): built by default, not
# registered with ctest, not run by CI. The composite solver over CSR on n^3 Poisson boxes
# beside today's uniform Mgpcg and Eigen's diagonal-preconditioned CG, measured in one run.
# Run: build/bin/cagebake_bench_composite [--sizes 63,127] [--lanes 8] [--repeat 3] [--no-eigen]
add_executable(cagebake_bench_composite composite_bench.cpp ../unit/composite_poisson.cpp)
target_include_directories(cagebake_bench_composite PRIVATE ${PROJECT_SOURCE_DIR}/bake/src ${PROJECT_SOURCE_DIR}/tests/unit)
target_link_libraries(cagebake_bench_composite PRIVATE cagebake_bake cagebake_grids Eigen3::Eigen TBB::tbb)

# The composite MGPCG on the adaptive layout's composite hierarchy (sphere). Not registered with ctest.
# Run: build/bin/cagebake_bench_composite_on_adaptive 5 48 96 192
add_executable(cagebake_bench_composite_on_adaptive composite_on_adaptive_bench.cpp ../unit/adaptive_test_support.cpp)
target_include_directories(cagebake_bench_composite_on_adaptive PRIVATE ${PROJECT_SOURCE_DIR}/bake/src ${PROJECT_SOURCE_DIR}/tests/unit)
target_link_libraries(cagebake_bench_composite_on_adaptive PRIVATE cagebake_bake cagebake_grids Eigen3::Eigen TBB::tbb)

# Adaptive (version-2) bakes (docs/runtime.md "Adaptive bakes"): built by default, not registered
# with ctest, not run by CI. A synthetic 3-level bake (~1.1 M samples x 16 vertices) written once,
# then open, sampling and bind timed, with the version-1 sampling path as the baseline.
# Run: build/bin/cagebake_bench_adaptive_runtime [--box N] [--points M] [--repeat R] [--out FILE]
add_executable(cagebake_bench_adaptive_runtime adaptive_bench.cpp ../support/synthetic_adaptive_bake.cpp)
target_include_directories(cagebake_bench_adaptive_runtime PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(cagebake_bench_adaptive_runtime PRIVATE cagebake_runtime TBB::tbb)

# First touch of fresh memory, 4 KiB against huge pages (grids/huge_pages.h): built by default,
# not registered with ctest, not run by CI. Run: build/bin/cagebake_bench_page_touch [MiB]
add_executable(cagebake_bench_page_touch page_touch.cpp)

# Independent Q1 FEM reference for axis-aligned prism cages (docs/harmonic.md "Adaptive bake:
# accuracy"): tensor mesh fitted to every face, graded toward re-entrant corners, z modes + Eigen
# sparse Cholesky. Built by default, not run by CI. Run: build/bin/cagebake_prism_fem CAGE POINTS.xyz --h 0.01
add_executable(cagebake_prism_fem prism_fem_reference.cpp)
target_link_libraries(cagebake_prism_fem PRIVATE cagebake_mesh_io Eigen3::Eigen nlohmann_json::nlohmann_json)
# The adaptive bake's 2x re-entrant patch against that reference (L prism at 48, ~8 s quiet):
# lower error near the edge than without it, sum w / linear precision, verify, --threads 1 == 2.
add_test(NAME adaptive_reentrant_patch
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/adaptive_patch_check.py $<TARGET_FILE_DIR:cagebake>
          ${CMAKE_BINARY_DIR}/adaptive_patch_check)
set_tests_properties(adaptive_reentrant_patch PROPERTIES LABELS cli SKIP_RETURN_CODE 77 TIMEOUT 120)

# Positive mean value coordinates beside mean value coordinates (docs/coordinates.md "Positive
# mean value coordinates"): built by default, not registered with ctest.
# Run: build/bin/cagebake_bench_pmvc [--threads N] [--samples S] [--reference R] [--repeat K] [MODEL...]
add_executable(cagebake_bench_pmvc pmvc_bench.cpp)
target_link_libraries(cagebake_bench_pmvc PRIVATE cagebake_bake cagebake_mesh_io TBB::tbb)
target_compile_definitions(cagebake_bench_pmvc PRIVATE CAGEBAKE_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data/qmvc")
# The stated PMVC sampling error against the linear precision exact PMVC keep inside a cage
# (docs/coordinates.md). Run: build/bin/cagebake_bench_pmvc_bound [--samples S] [--reference R] [MODEL]
add_executable(cagebake_bench_pmvc_bound pmvc_bound_check.cpp)
target_link_libraries(cagebake_bench_pmvc_bound PRIVATE cagebake_bake cagebake_mesh_io)
target_compile_definitions(cagebake_bench_pmvc_bound PRIVATE CAGEBAKE_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data/qmvc")
