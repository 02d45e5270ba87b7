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
