"""cagebake for Blender: bake a cage, bind a model to it, deform it live through an armature,
import cagebake's glTF skins. docs/blender.md; built into build/blender/ by the CMake target
cagebake_blender_addon (a folder and a zip)."""

bl_info = {
    "name": "cagebake",
    "author": "cagebake",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > cagebake; File > Import > cagebake skin",
    "description": "Cage-based deformation: harmonic / mean value weights as a live armature rig",
    "category": "Rigging",
}

import bpy  # noqa: E402
from bpy.props import StringProperty  # noqa: E402

from . import ops, rig  # noqa: E402,F401


class CagebakePreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    module_folder: StringProperty(
        name="cagebake module folder", subtype="DIR_PATH", default="",
        description="Folder holding the cagebake Python module (cagebake.cpython-311-*.so); empty: "
                    "CAGEBAKE_PYTHONPATH, then the build that made this add-on, then sys.path")

    def draw(self, _context):
        self.layout.prop(self, "module_folder")


def register():
    bpy.utils.register_class(CagebakePreferences)
    ops.register()


def unregister():
    ops.unregister()
    bpy.utils.unregister_class(CagebakePreferences)
