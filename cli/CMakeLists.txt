# The cagebake command line: thin subcommands over the libraries.
add_executable(cagebake
  main.cpp
  bake_command.cpp
  adaptive_options.cpp
  cli_support.cpp
  bind_command.cpp
  deform_command.cpp
  export_command.cpp
  info_command.cpp
  verify_command.cpp
  verify_bake_command.cpp
  verify_levels.cpp
  merge_command.cpp
  verify_partial_command.cpp
  plan_command.cpp)
target_compile_definitions(cagebake PRIVATE CAGEBAKE_VERSION="${CAGEBAKE_VERSION}")
target_link_libraries(cagebake PRIVATE cagebake_bake cagebake_bake_vdb cagebake_runtime cagebake_verify cagebake_mesh_io
  CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)
target_link_libraries(cagebake PRIVATE cagebake_bind cagebake_export)
cagebake_install_rpath(cagebake ${CMAKE_INSTALL_BINDIR})
install(TARGETS cagebake RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
