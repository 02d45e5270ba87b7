"""The add-on's operators and its sidebar panel (View3D > Sidebar > cagebake); docs/blender.md.

  cagebake.bake_cage   bake the active cage object's harmonic coordinates to a .vdb
  cagebake.bind        bind the active model object to the cage object (from a bake, or mean
                       value coordinates) and rig it live (rig.build_rig)
  cagebake.unrig       remove the rig
  cagebake.import_glb  import a .glb from `cagebake export` (Blender's glTF importer, with the
                       shading option that works with Debian's numpy)
Every computation is the cagebake module's (module_path.load_cagebake).
"""
import os
import time

import bpy
from bpy.props import EnumProperty, IntProperty, PointerProperty, StringProperty

from . import rig
from .module_path import load_cagebake


def _is_mesh(_self, ob):
    return ob.type == "MESH"


class CagebakeSettings(bpy.types.PropertyGroup):
    cage: PointerProperty(name="Cage", type=bpy.types.Object, poll=_is_mesh,
                          description="The closed triangle (or polygon) cage mesh object")
    bake_path: StringProperty(name="Bake", subtype="FILE_PATH", default="//cage.vdb",
                              description="Harmonic bake (.vdb) of the cage: written by Bake, read by Bind")
    resolution: IntProperty(name="Resolution", default=128, min=8, max=1024,
                            description="Grid cells along the cage's longest side (cagebake bake --resolution)")
    method: EnumProperty(name="Weights", default="HARMONIC", items=[
        ("HARMONIC", "Harmonic (bake)", "Sample the bake (cagebake bind BAKE MODEL)"),
        ("MVC", "Mean value", "Closed-form mean value coordinates (cagebake bind CAGE MODEL --method mvc)")])
    max_influences: IntProperty(name="Max influences", default=0, min=0, max=64,
                                description="Keep at most K weights per vertex, chosen as cagebake bind --max-influences (0: all)")
    weights_path: StringProperty(name="Save weights", subtype="FILE_PATH", default="",
                                 description="Optional: write the bound weights here (.cbw) for cagebake deform/export")


def _settings(context):
    return context.scene.cagebake


# What the cagebake module raises for bad input, missing files and memory (docs/python.md).
_FAILURES = (ImportError, ValueError, OSError, MemoryError)


def _refuse(op, why):
    """Reports why as the operator's ERROR and cancels it."""
    op.report({"ERROR"}, why)
    return {"CANCELLED"}


def _run(op, work):
    """The operators' common end: work() does the job and returns the INFO line; a cagebake
    failure is reported as the operator's ERROR and cancels it."""
    try:
        message = work()
    except _FAILURES as e:
        return _refuse(op, str(e))
    op.report({"INFO"}, message)
    return {"FINISHED"}


def bind_weights(cb, cage, model, method, bake_path="", max_influences=0):
    """cagebake.Weights of `model`'s world vertices for `cage` (world space)."""
    points = rig.world_vertices(model)
    cage_v = rig.world_vertices(cage)
    if method == "MVC":
        if max_influences:
            raise ValueError("max influences applies to harmonic bakes only (mean value rows are exported unchanged)")
        return cb.bind_mean_value(cage_v, rig.triangles(cage), points)
    bake = cb.open_bake(bpy.path.abspath(bake_path))
    baked = bake.cage_vertices
    if baked.shape != cage_v.shape or float(abs(baked - cage_v).max()) > 1e-5 * float(
            max(1e-30, ((cage_v.max(0) - cage_v.min(0)) ** 2).sum() ** 0.5)):
        raise ValueError(f"{bake_path}: the bake is of another cage (or the cage object moved since it was baked): "
                         f"bake it again")
    return cb.bind(bake, points, max_influences=max_influences)


class CAGEBAKE_OT_bake_cage(bpy.types.Operator):
    """Bake harmonic coordinates of the cage object (cagebake bake)"""
    bl_idname = "cagebake.bake_cage"
    bl_label = "Bake cage"
    bl_options = {"REGISTER"}

    def execute(self, context):
        s = _settings(context)
        cage = s.cage or context.active_object
        if cage is None or cage.type != "MESH":
            return _refuse(self, "choose a cage mesh object")

        def bake():
            cb = load_cagebake()
            path = bpy.path.abspath(s.bake_path)
            t = time.perf_counter()
            cb.bake(rig.world_vertices(cage), rig.triangles(cage), path, resolution=s.resolution)
            return f"baked {cage.name} at {s.resolution} in {time.perf_counter() - t:.1f} s -> {path}"
        return _run(self, bake)


class CAGEBAKE_OT_bind(bpy.types.Operator):
    """Bind the active model object to the cage and rig it: moving the cage's vertices moves the model"""
    bl_idname = "cagebake.bind"
    bl_label = "Bind and rig"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        s = _settings(context)
        model, cage = context.active_object, s.cage
        if model is None or model.type != "MESH" or cage is None or model == cage:
            return _refuse(self, "make the model the active object and choose a different cage object")
        if context.mode != "OBJECT":
            return _refuse(self, "bind in Object Mode (the rig's bones are made in the armature's Edit Mode)")

        def bind_and_rig():
            t = time.perf_counter()
            weights = bind_weights(load_cagebake(), cage, model, s.method, s.bake_path, s.max_influences)
            bind_seconds = time.perf_counter() - t
            if s.weights_path:
                weights.save(bpy.path.abspath(s.weights_path))
            _, rig_seconds = rig.build_rig(cage, model, weights)
            rig.register_handlers()
            return f"bound {len(weights)} vertices in {bind_seconds:.2f} s, rigged in {rig_seconds:.2f} s"
        return _run(self, bind_and_rig)


class CAGEBAKE_OT_unrig(bpy.types.Operator):
    """Remove the cage rig from the active model object"""
    bl_idname = "cagebake.unrig"
    bl_label = "Remove rig"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        if context.active_object is None:
            return {"CANCELLED"}
        rig.unrig(context.active_object)
        return {"FINISHED"}


class CAGEBAKE_OT_import_glb(bpy.types.Operator):
    """Import a skin written by cagebake export (.glb / .gltf)"""
    bl_idname = "cagebake.import_glb"
    bl_label = "Import cagebake glTF"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(subtype="FILE_PATH")
    filter_glob: StringProperty(default="*.glb;*.gltf", options={"HIDDEN"})

    def invoke(self, context, _event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        if not os.path.isfile(self.filepath):
            return _refuse(self, f"{self.filepath}: no such file")
        # import_shading='NORMALS' (the importer's default) fails with Debian's numpy 1.24 (np.bool).
        return bpy.ops.import_scene.gltf(filepath=self.filepath, import_shading="SMOOTH")


class CAGEBAKE_PT_panel(bpy.types.Panel):
    bl_label = "cagebake"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "cagebake"

    def draw(self, context):
        s, col = _settings(context), self.layout.column()
        col.prop(s, "cage")
        col.prop(s, "method")
        if s.method == "HARMONIC":
            col.prop(s, "bake_path")
            col.prop(s, "resolution")
            col.operator(CAGEBAKE_OT_bake_cage.bl_idname)
            col.prop(s, "max_influences")
        col.prop(s, "weights_path")
        col.operator(CAGEBAKE_OT_bind.bl_idname)
        col.operator(CAGEBAKE_OT_unrig.bl_idname)
        col.operator(CAGEBAKE_OT_import_glb.bl_idname)


def _menu_import(self, _context):
    self.layout.operator(CAGEBAKE_OT_import_glb.bl_idname, text="cagebake skin (.glb/.gltf)")


CLASSES = (CagebakeSettings, CAGEBAKE_OT_bake_cage, CAGEBAKE_OT_bind, CAGEBAKE_OT_unrig, CAGEBAKE_OT_import_glb,
           CAGEBAKE_PT_panel)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Scene.cagebake = PointerProperty(type=CagebakeSettings)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    rig.register_handlers()


def unregister():
    rig.unregister_handlers()
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    del bpy.types.Scene.cagebake
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
