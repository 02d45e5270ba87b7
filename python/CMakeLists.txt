# The `cagebake` Python module (pybind11 + numpy; docs/python.md), built into
# ${CMAKE_BINARY_DIR}/python for Debian's /usr/bin/python3. Skipped (with a message) when
# pybind11 or the Python headers are missing, and in sanitizer builds (an ASan module cannot be
# imported by a plain interpreter).
option(CAGEBAKE_PYTHON "Build the cagebake Python module" ON)
if(NOT CAGEBAKE_PYTHON OR CAGEBAKE_SANITIZE)
  return()
endif()
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "cagebake: Python module not built (needs python3-dev and pybind11-dev: scripts/setup.sh)")
  return()
endif()
pybind11_add_module(cagebake_python MODULE NO_EXTRAS src/cagebake_python.cpp src/python_bake.cpp)
set_target_properties(cagebake_python PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
set_target_properties(cagebake_python PROPERTIES
  OUTPUT_NAME cagebake
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/python")
target_compile_definitions(cagebake_python PRIVATE CAGEBAKE_VERSION="${CAGEBAKE_VERSION}")
target_link_libraries(cagebake_python PRIVATE cagebake_runtime cagebake_bake cagebake_bake_vdb cagebake_bind cagebake_mesh_io TBB::tbb)
set(CAGEBAKE_PYTHON_MODULE_DIR "${CMAKE_BINARY_DIR}/python" CACHE INTERNAL "where the cagebake module is built")

# Installed next to the numpy-only weights reader, in CAGEBAKE_INSTALL_PYTHONDIR (relative to the
# prefix; docs/install.md): PYTHONPATH=PREFIX/<that> python3 -c "import cagebake".
set(CAGEBAKE_INSTALL_PYTHONDIR "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
    CACHE STRING "Where the cagebake Python module is installed, relative to the prefix")
cagebake_install_rpath(cagebake_python ${CAGEBAKE_INSTALL_PYTHONDIR})
install(TARGETS cagebake_python LIBRARY DESTINATION ${CAGEBAKE_INSTALL_PYTHONDIR} COMPONENT python)
install(FILES cagebake_weights.py DESTINATION ${CAGEBAKE_INSTALL_PYTHONDIR} COMPONENT python)
# The farm driver (docs/farm.md): python3 -m cagebake.farm, found through the module's __path__.
install(FILES cagebake/farm.py cagebake/farm_tasks.py DESTINATION ${CAGEBAKE_INSTALL_PYTHONDIR}/cagebake COMPONENT python)
