"""Finds the `cagebake` Python module (docs/blender.md, "How the add-on finds cagebake").

Blender 3.4 from Debian runs Debian's Python 3.11, the interpreter the module is built for, so
the module built by the cagebake build (build/python/cagebake.cpython-311-*.so) loads as it is.
Searched in this order, the first folder that holds it wins:
  1. the add-on preference "cagebake module folder" (empty by default);
  2. the environment variable CAGEBAKE_PYTHONPATH (folders separated by ':');
  3. the folder of the build that made this add-on (written into _build_paths.py by CMake);
  4. Blender's own sys.path (e.g. an installed cagebake in /usr/local/lib/python3.11/dist-packages).
"""
import importlib
import os
import sys

ADDON = __package__ or "cagebake_blender"


def _build_paths():
    try:
        from . import _build_paths as bp
        return bp
    except ImportError:
        return None


def candidate_folders():
    folders = []
    try:
        import bpy
        prefs = bpy.context.preferences.addons[ADDON].preferences
        if prefs.module_folder:
            folders.append(bpy.path.abspath(prefs.module_folder))
    except (KeyError, AttributeError, ImportError):
        pass
    folders += [f for f in os.environ.get("CAGEBAKE_PYTHONPATH", "").split(os.pathsep) if f]
    bp = _build_paths()
    if bp is not None and bp.PYTHON_MODULE_DIR:
        folders.append(bp.PYTHON_MODULE_DIR)
    return folders


def load_cagebake():
    """The `cagebake` module; ImportError saying where it looked when it is nowhere."""
    if "cagebake" in sys.modules:
        return sys.modules["cagebake"]
    looked = []
    for folder in candidate_folders():
        looked.append(folder)
        if os.path.isdir(folder) and any(n.startswith("cagebake.") and n.endswith(".so") for n in os.listdir(folder)):
            if folder not in sys.path:
                sys.path.insert(0, folder)
            break
    try:
        return importlib.import_module("cagebake")
    except ImportError as e:
        raise ImportError(
            f"the cagebake Python module was not found (looked in {looked or 'no folder'} and sys.path: {e}); "
            "build it (scripts/build.sh) and set the add-on's 'cagebake module folder' or CAGEBAKE_PYTHONPATH "
            "to the build's python/ folder") from e
