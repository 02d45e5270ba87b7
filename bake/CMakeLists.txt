# cagebake_bake: the offline computations (closed-form coordinates now, the harmonic baker later).
add_library(cagebake_bake
  src/mean_value.cpp
  src/green.cpp
  src/green_lipman.cpp
  src/laplace_system.cpp
  src/mgpcg.cpp)
target_include_directories(cagebake_bake PUBLIC include)
target_link_libraries(cagebake_bake PUBLIC cagebake_grids TBB::tbb)
