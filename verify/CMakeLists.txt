# cagebake_verify: the checks and the HTML report of `cagebake verify BAKE.vdb` (docs/verify.md).
# OpenVDB only in src/bake_grid_table.cpp; libpng only in src/png_image.cpp.
add_library(cagebake_verify
  src/bake_grid_table.cpp
  src/bake_checks.cpp
  src/bake_report.cpp
  src/png_image.cpp)
cagebake_public_includes(cagebake_verify ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cagebake_verify
  PUBLIC cagebake_grids
  PRIVATE cagebake_bake cagebake_bake_file cagebake_runtime nlohmann_json::nlohmann_json PNG::PNG TBB::tbb)

# Installed as cagebake::verify.
cagebake_install_library(cagebake_verify verify HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
