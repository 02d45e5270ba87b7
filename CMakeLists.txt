cmake_minimum_required(VERSION 3.18)
project(cagebake VERSION 0.1.0 DESCRIPTION "Cage-based deformation toolkit" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(CAGEBAKE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CAGEBAKE_BUILD_TESTS "Build the tests and benchmarks" ON)
option(CAGEBAKE_FUZZ "Build the libFuzzer harnesses (clang; scripts/fuzz.sh)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(CAGEBAKE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CAGEBAKE_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # Coverage instrumentation for every library; the harnesses link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CAGEBAKE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(TBB REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)   # messages (Debian libfmt-dev)
find_package(ZLIB REQUIRED)  # the weights file's CRC-32 (Debian zlib1g-dev)
# Debian ships only OpenVDB's Find module (../shared/notes/openvdb.md); it needs Boost iostreams.
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
# Where FindOpenVDB.cmake came from: the installed package config looks there too (docs/install.md).
find_file(CAGEBAKE_FIND_OPENVDB FindOpenVDB.cmake PATHS ${CMAKE_MODULE_PATH} NO_DEFAULT_PATH)
if(CAGEBAKE_FIND_OPENVDB)
  get_filename_component(CAGEBAKE_OPENVDB_MODULE_DIR "${CAGEBAKE_FIND_OPENVDB}" DIRECTORY)
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)  # the composite solver's coarsest solve (Debian libeigen3-dev)
find_package(PNG REQUIRED)  # the verify report's pictures (Debian libpng-dev)
find_package(embree 3 REQUIRED)  # positive mean value coordinates' occlusion rays (Debian libembree-dev)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CAGEBAKE_VERSION "${PROJECT_VERSION}")
# cmake --install BUILD --prefix DIR: CLI, libraries, headers, CMake package, Python module, docs.
include(cmake/CagebakeInstall.cmake)

# Dependency direction: grids <- bake, grids <- runtime; bind sits on both (closed-form binds
# and the harmonic bind's mean value outside); cli on all of them.
add_subdirectory(grids)
add_subdirectory(bake)
add_subdirectory(runtime)
add_subdirectory(bind)
add_subdirectory(verify)
add_subdirectory(export)
add_subdirectory(cli)
add_subdirectory(python)
add_subdirectory(blender)

install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT doc)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs COMPONENT doc FILES_MATCHING PATTERN "*.md")
cagebake_install_package()

if(CAGEBAKE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(CAGEBAKE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
