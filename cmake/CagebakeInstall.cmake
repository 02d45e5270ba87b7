# Install and export helpers (docs/install.md). Every library calls cagebake_install_library()
# in its own CMakeLists.txt; the top CMakeLists.txt includes this file and, last,
# cagebake_install_package() writes the CMake package that find_package(cagebake) reads.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(CAGEBAKE_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/cagebake" CACHE STRING
    "Where the cagebake CMake package (cagebakeConfig.cmake) is installed, relative to the prefix")

# cagebake_install_library(TARGET NAME [HEADERS DIR]): installs the static library TARGET as
# cagebake::NAME in the export set, and (HEADERS) the public headers under DIR/cagebake. Its
# include directory must be given as cagebake_public_includes(TARGET DIR).
function(cagebake_install_library target name)
  cmake_parse_arguments(ARG "" "HEADERS" "" ${ARGN})
  # Shared where BUILD_SHARED_LIBS is on (Debian's FindOpenVDB.cmake turns it on for the whole
  # project): the installed libraries find each other next to themselves.
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} INSTALL_RPATH "$ORIGIN")
  add_library(cagebake::${name} ALIAS ${target})
  install(TARGETS ${target} EXPORT cagebakeTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  if(ARG_HEADERS)
    install(DIRECTORY ${ARG_HEADERS}/cagebake DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev
            FILES_MATCHING PATTERN "*.h")
  endif()
endfunction()

# An installed executable or module at DESTINATION (relative to the prefix) finds the installed
# libraries through a relative RPATH, so the prefix can be moved.
function(cagebake_install_rpath target destination)
  file(RELATIVE_PATH rel "/prefix/${destination}" "/prefix/${CMAKE_INSTALL_LIBDIR}")
  set_target_properties(${target} PROPERTIES INSTALL_RPATH "$ORIGIN/${rel}")
endfunction()

# The include directory of a library: its source folder when building, include/ when installed.
function(cagebake_public_includes target dir)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${dir}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
endfunction()

# The package: cagebakeTargets.cmake (the export set), cagebakeConfig.cmake (its dependencies,
# cmake/cagebakeConfig.cmake.in) and the version file.
function(cagebake_install_package)
  install(EXPORT cagebakeTargets NAMESPACE cagebake:: DESTINATION ${CAGEBAKE_INSTALL_CMAKEDIR} COMPONENT dev)
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cagebakeConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/cagebakeConfig.cmake
                                INSTALL_DESTINATION ${CAGEBAKE_INSTALL_CMAKEDIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/cagebakeConfigVersion.cmake
                                   VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/cagebakeConfig.cmake ${PROJECT_BINARY_DIR}/cagebakeConfigVersion.cmake
          DESTINATION ${CAGEBAKE_INSTALL_CMAKEDIR} COMPONENT dev)
endfunction()
