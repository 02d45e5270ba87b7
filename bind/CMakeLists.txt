# cagebake_bind: binding policy shared by the CLI and the Python module (docs/coordinates.md):
# mean value and Green binds to BoundWeights (reach check, outside policy), and the harmonic
# bind whose points outside get mean value coordinates (--outside mvc). Above runtime and bake,
# so that the runtime never depends on the baker.
add_library(cagebake_bind
  src/closed_form_bind.cpp
  src/harmonic_outside.cpp
  src/finite_check.cpp)
cagebake_public_includes(cagebake_bind ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cagebake_bind PUBLIC cagebake_runtime cagebake_bake PRIVATE TBB::tbb)

# Installed as cagebake::bind.
cagebake_install_library(cagebake_bind bind HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
