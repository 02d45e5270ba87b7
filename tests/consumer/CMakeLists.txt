# A project outside the cagebake tree that uses an installed cagebake (docs/install.md):
#   cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=PREFIX && cmake --build B && B/consumer BAKE.vdb
# Only the runtime: its link line must hold no OpenMesh, CLI11 or Eigen (the CTest checks it).
cmake_minimum_required(VERSION 3.18)
project(cagebake_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

if(DEFINED BUILD_SHARED_LIBS)
  message(FATAL_ERROR "BUILD_SHARED_LIBS is defined before find_package: this check needs it undefined")
endif()
find_package(cagebake 0.1 REQUIRED COMPONENTS runtime)
# Finding cagebake (and through it Debian's FindOpenVDB.cmake) leaves the caller's settings alone.
if(DEFINED BUILD_SHARED_LIBS)
  message(FATAL_ERROR "find_package(cagebake) set BUILD_SHARED_LIBS in the caller's scope")
endif()
# Every component (with OpenMesh, libpng, nlohmann-json found for them) is there too.
find_package(cagebake 0.1 REQUIRED)
foreach(t grids bake_file runtime mesh_io bake bake_vdb bind verify)
  if(NOT TARGET cagebake::${t})
    message(FATAL_ERROR "cagebake::${t} is missing")
  endif()
endforeach()
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE cagebake::runtime)

# Each header cagebake::runtime offers (grids/, runtime/; not the *_vdb.h ones, which include
# OpenVDB's own headers) compiled alone against the installed tree: self-contained, and needing
# nothing uninstalled. On by default; the install test builds it.
option(CAGEBAKE_CONSUMER_HEADERS "Compile every runtime header alone" ON)
if(CAGEBAKE_CONSUMER_HEADERS)
  get_target_property(_includes cagebake::grids INTERFACE_INCLUDE_DIRECTORIES)
  list(GET _includes 0 _include_dir)
  file(GLOB _headers RELATIVE "${_include_dir}" "${_include_dir}/cagebake/grids/*.h" "${_include_dir}/cagebake/runtime/*.h")
  list(FILTER _headers EXCLUDE REGEX "_vdb\\.h$")
  set(_sources "")
  foreach(h IN LISTS _headers)
    string(MAKE_C_IDENTIFIER "${h}" name)
    set(src "${CMAKE_CURRENT_BINARY_DIR}/headers/${name}.cpp")
    file(WRITE "${src}.in" "#include \"${h}\"\n")
    configure_file("${src}.in" "${src}" COPYONLY)
    list(APPEND _sources "${src}")
  endforeach()
  add_library(consumer_headers OBJECT ${_sources})
  target_link_libraries(consumer_headers PRIVATE cagebake::runtime)
  add_dependencies(consumer consumer_headers)
endif()
