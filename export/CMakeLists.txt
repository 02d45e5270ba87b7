# cagebake_export: bound weights into the formats engines and DCCs play (docs/export.md):
# glTF 2.0 skins (tinygltf), PC2 / MDD point caches, the truncation cost. Above grids and
# runtime (the influence limit, the deformer).
# tinygltf: Debian's libtinygltf-dev, a shared library. Linked by name (-ltinygltf, as its
# README.Debian suggests) so that the installed package needs no TinyGLTF CMake package.
find_package(TinyGLTF REQUIRED)
add_library(cagebake_export
  src/skin_influences.cpp
  src/gltf_skin.cpp
  src/point_cache.cpp
  src/truncation_cost.cpp)
cagebake_public_includes(cagebake_export ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cagebake_export PUBLIC cagebake_grids cagebake_runtime PRIVATE tinygltf TBB::tbb)

# Installed as cagebake::export (the CLI links it).
cagebake_install_library(cagebake_export export HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
