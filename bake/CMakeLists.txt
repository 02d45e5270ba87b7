# cagebake_bake: the offline computations (closed-form coordinates now, the harmonic baker later).
add_library(cagebake_bake
  src/mean_value.cpp
  src/green.cpp
  src/green_lipman.cpp
  src/laplace_system.cpp
  src/mgpcg.cpp
  src/bake_domain.cpp
  src/cage_voxelizer.cpp
  src/exterior_band.cpp
  src/harmonic_bake.cpp)
target_include_directories(cagebake_bake PUBLIC include)
target_link_libraries(cagebake_bake PUBLIC cagebake_grids TBB::tbb)
# cagebake_bake_vdb: the OpenVDB side of a bake (signed distance grid); kept apart so the
# solver and the closed forms build without OpenVDB headers.
add_library(cagebake_bake_vdb src/cage_sdf.cpp src/bake_writer.cpp)
target_include_directories(cagebake_bake_vdb PUBLIC include)
target_link_libraries(cagebake_bake_vdb PUBLIC cagebake_bake cagebake_bake_file)
