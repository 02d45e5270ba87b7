# cagebake_grids: what bake and runtime share (cage model and checks, weights format).
# No OpenMesh here: the runtime links this alone.
add_library(cagebake_grids
  src/atomic_file.cpp
  src/byte_size.cpp
  src/cage.cpp
  src/input_file.cpp
  src/self_intersection.cpp
  src/mesh.cpp
  src/number_text.cpp
  src/posed_cage.cpp
  src/triangle_geometry.cpp
  src/weights_checks.cpp
  src/weights_file.cpp)
cagebake_public_includes(cagebake_grids ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cagebake_grids PRIVATE ZLIB::ZLIB fmt::fmt)  # the weights file's CRC-32; messages

# cagebake_mesh_io: mesh and point-list files (CLI, bake, tests). Own readers/writers for
# .obj .off .xyz (and writers for .ply .stl); OpenMesh for reading .ply .stl .om and writing .om.
add_library(cagebake_mesh_io
  src/mesh_io.cpp
  src/obj_format.cpp
  src/off_format.cpp
  src/openmesh_format.cpp
  src/ply_format.cpp
  src/stl_format.cpp)
target_link_libraries(cagebake_mesh_io PUBLIC cagebake_grids PRIVATE OpenMeshCore)

# cagebake_bake_file: the bake .vdb format (OpenVDB), shared by the baker and the runtime.
add_library(cagebake_bake_file src/bake_file.cpp src/bake_grid_reader.cpp src/bake_grid_spool.cpp src/adaptive_bake_file.cpp)
target_link_libraries(cagebake_bake_file PUBLIC cagebake_grids OpenVDB::openvdb TBB::tbb PRIVATE fmt::fmt)

# Installed as cagebake::grids, cagebake::mesh_io, cagebake::bake_file (one header tree).
cagebake_install_library(cagebake_grids grids HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
cagebake_install_library(cagebake_mesh_io mesh_io)
cagebake_install_library(cagebake_bake_file bake_file)
