# cagebake_runtime: deformation from bound weights. Depends on grids only (never on bake).
add_library(cagebake_runtime src/deformer.cpp)
target_include_directories(cagebake_runtime PUBLIC include)
target_link_libraries(cagebake_runtime PUBLIC cagebake_grids TBB::tbb)
