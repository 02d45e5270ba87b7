# cagebake_runtime: deformation from bound weights, and binding from a harmonic bake (.vdb).
# Depends on grids only (never on bake, OpenMesh or CLI11); OpenVDB only through
# cagebake_bake_file, and only src/harmonic_bake_file.cpp and src/adaptive_bake_file.cpp (version 2)
# include its headers.
add_library(cagebake_runtime
  src/deformer.cpp
  src/bake_samples.cpp
  src/bake_levels.cpp
  src/adaptive_bake_file.cpp
  src/binder.cpp
  src/influence_limit.cpp
  src/surface_blend.cpp
  src/harmonic_bake_file.cpp
  src/bake_samples_compare.cpp
  src/bake_table.cpp
  src/bake_part_table.cpp)
cagebake_public_includes(cagebake_runtime ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cagebake_runtime PUBLIC cagebake_grids cagebake_bake_file TBB::tbb PRIVATE fmt::fmt ZLIB::ZLIB)

# Installed as cagebake::runtime: its link line is grids, bake_file, OpenVDB and TBB only
# (tests/consumer checks it).
cagebake_install_library(cagebake_runtime runtime HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Eigen (header-only) for the influence fit's small dense QP; private, so the installed
# runtime's link line stays without it.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_include_directories(cagebake_runtime SYSTEM PRIVATE $<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>)
