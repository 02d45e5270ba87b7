# libFuzzer harnesses for the file readers (-DCAGEBAKE_FUZZ=ON, clang only; run with
# scripts/fuzz.sh, documented in docs/robustness.md). Not part of the normal build or CI.
foreach(harness fuzz_mesh_reader fuzz_weights_reader fuzz_bake_metadata)
  add_executable(${harness} ${harness}.cpp)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_mesh_reader PRIVATE cagebake_mesh_io)
target_link_libraries(fuzz_weights_reader PRIVATE cagebake_grids)
target_link_libraries(fuzz_bake_metadata PRIVATE cagebake_bake_file)
