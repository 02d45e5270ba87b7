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
# Debian ships only OpenVDB's Find module (../shared/notes/openvdb.md); it needs Boost iostreams.
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(PNG REQUIRED)  # the verify report's pictures (Debian libpng-dev)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CAGEBAKE_VERSION "${PROJECT_VERSION}")

# Dependency direction: grids <- bake, grids <- runtime; cli sits on top of both.
add_subdirectory(grids)
add_subdirectory(bake)
add_subdirectory(runtime)
add_subdirectory(verify)
add_subdirectory(cli)
add_subdirectory(python)

if(CAGEBAKE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(CAGEBAKE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
