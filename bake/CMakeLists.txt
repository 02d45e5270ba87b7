# cagebake_bake: the offline computations (closed-form coordinates now, the harmonic baker later).
add_library(cagebake_bake
  src/mean_value.cpp
  src/positive_mean_value.cpp
  src/pmvc_visible_part.cpp
  src/cage_occlusion.cpp
  src/green.cpp
  src/green_lipman.cpp
  src/laplace_system.cpp
  src/mgpcg.cpp
  src/multigrid_hierarchy.cpp
  src/multigrid_vcycle.cpp
  src/coarsest_solve.cpp
  src/galerkin_product.cpp
  src/composite_coarsest.cpp
  src/composite_mgpcg.cpp
  src/bake_domain.cpp
  src/cage_voxelizer.cpp
  src/sample_blocks.cpp
  src/exterior_band.cpp
  src/band_planner.cpp
  src/surface_cells.cpp
  src/reentrant_patch.cpp
  src/adaptive_patch.cpp
  src/harmonic_bake.cpp
  src/uniform_bake_plan.cpp
  src/adaptive_layout.cpp
  src/octree_nodes.cpp
  src/composite_system.cpp
  src/composite_prolongation.cpp
  src/control_handles.cpp)
cagebake_public_includes(cagebake_bake ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cagebake_bake PUBLIC cagebake_grids TBB::tbb)
# nlohmann-json (header-only): the control handle file and metadata (control_handles.cpp).
target_link_libraries(cagebake_bake PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
# Eigen (header-only): the composite solver's coarsest direct solve (composite_coarsest.cpp only).
target_link_libraries(cagebake_bake PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
# Embree 3 (Debian libembree-dev): the occlusion rays of positive mean value coordinates
# (cage_occlusion.cpp only).
target_link_libraries(cagebake_bake PRIVATE embree)
# Optionally compile the solver's lane loops for the building machine's vector unit
# (docs/harmonic.md "Performance": Ogre at 128 0.73 s against 0.87-0.96 s with AVX-512 here).
# Off by default: such a binary stops with an illegal instruction on an older CPU. No fused
# multiply-adds (-ffp-contract=off), so its files are bitwise the portable build's.
option(CAGEBAKE_NATIVE_SOLVER "Compile the multigrid solver for this machine's CPU (-march=native; the binary then runs only on CPUs like it)" OFF)
if(CAGEBAKE_NATIVE_SOLVER AND NOT CAGEBAKE_FUZZ)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native CAGEBAKE_HAVE_MARCH_NATIVE)
  # GCC keeps AVX-512 code to 256-bit vectors unless told; 16 float lanes fill one 512-bit one.
  check_cxx_compiler_flag(-mprefer-vector-width=512 CAGEBAKE_HAVE_VECTOR_WIDTH_512)
  set(_solver_flags "")
  if(CAGEBAKE_HAVE_MARCH_NATIVE)
    list(APPEND _solver_flags -march=native -ffp-contract=off)
  endif()
  if(CAGEBAKE_HAVE_VECTOR_WIDTH_512)
    list(APPEND _solver_flags -mprefer-vector-width=512)
  endif()
  set_source_files_properties(src/mgpcg.cpp src/coarsest_solve.cpp src/composite_mgpcg.cpp PROPERTIES COMPILE_OPTIONS "${_solver_flags}")
endif()
# pmvc_visible_part.cpp has AVX2/AVX-512 clones of one loop (target_clones); AVX-512 brings
# FMA, and no fused multiply-adds keeps every clone's bits the portable one's.
set_source_files_properties(src/pmvc_visible_part.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# cagebake_bake_vdb: the OpenVDB side of a bake (signed distance grid); kept apart so the
# solver and the closed forms build without OpenVDB headers.
add_library(cagebake_bake_vdb src/cage_sdf.cpp src/bake_writer.cpp src/bake_pipeline.cpp src/adaptive_bake.cpp
  src/partial_bake.cpp src/merge_bake.cpp)  # the last two: farm bakes (docs/farm.md)
cagebake_public_includes(cagebake_bake_vdb ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cagebake_bake_vdb PUBLIC cagebake_bake cagebake_bake_file PRIVATE nlohmann_json::nlohmann_json fmt::fmt
  cagebake_runtime)  # the table section is the runtime's table, built by its own code (writeBakeTable)

# Installed as cagebake::bake and cagebake::bake_vdb (one header tree).
cagebake_install_library(cagebake_bake bake HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
cagebake_install_library(cagebake_bake_vdb bake_vdb)
