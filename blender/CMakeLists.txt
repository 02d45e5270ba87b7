# The Blender add-on (docs/blender.md): build/blender/cagebake_blender/ (the sources plus
# _build_paths.py, which names this build's Python module folder and CLI) and
# build/blender/cagebake_blender.zip, installable with Edit > Preferences > Add-ons > Install.
# Pure Python: built by `cmake --build build --target cagebake_blender_addon` (in ALL).
file(GLOB CAGEBAKE_BLENDER_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cagebake_blender/*.py")
set(CAGEBAKE_BLENDER_DIR "${CMAKE_BINARY_DIR}/blender" CACHE INTERNAL "where the Blender add-on is built")
set(addon_dir "${CAGEBAKE_BLENDER_DIR}/cagebake_blender")
set(paths_in "${CMAKE_CURRENT_BINARY_DIR}/_build_paths.py.in")
file(WRITE "${paths_in}" "# Written by the cagebake build (blender/CMakeLists.txt): where this build's module and CLI are.\n"
  "PYTHON_MODULE_DIR = \"${CMAKE_BINARY_DIR}/python\"\nCLI = \"$<TARGET_FILE:cagebake>\"\n")
file(GENERATE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/_build_paths.py" INPUT "${paths_in}")
set(copied)
foreach(src ${CAGEBAKE_BLENDER_SOURCES})
  get_filename_component(name "${src}" NAME)
  add_custom_command(OUTPUT "${addon_dir}/${name}" COMMAND ${CMAKE_COMMAND} -E copy "${src}" "${addon_dir}/${name}"
    DEPENDS "${src}" VERBATIM)
  list(APPEND copied "${addon_dir}/${name}")
endforeach()
add_custom_command(OUTPUT "${addon_dir}/_build_paths.py"
  COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_BINARY_DIR}/_build_paths.py" "${addon_dir}/_build_paths.py"
  DEPENDS "${CMAKE_CURRENT_BINARY_DIR}/_build_paths.py" VERBATIM)
list(APPEND copied "${addon_dir}/_build_paths.py")
add_custom_command(OUTPUT "${CAGEBAKE_BLENDER_DIR}/cagebake_blender.zip"
  COMMAND ${CMAKE_COMMAND} -E rm -f cagebake_blender.zip
  COMMAND ${CMAKE_COMMAND} -E tar cf cagebake_blender.zip --format=zip cagebake_blender
  WORKING_DIRECTORY "${CAGEBAKE_BLENDER_DIR}" DEPENDS ${copied} VERBATIM)
add_custom_target(cagebake_blender_addon ALL DEPENDS "${CAGEBAKE_BLENDER_DIR}/cagebake_blender.zip")
