"""The live cage rig: an armature with one translation bone per cage vertex (docs/blender.md).

Harmonic and mean value deformation is linear blend skinning with one translation-only joint
per cage vertex: x' = x + sum_i w_i (c'_i - c_i). So the rig is
  - an armature object at the identity, bone "cage.<i>" with head c_i (the rest cage vertex, in
    world space), tail c_i + (0, L, 0) and roll 0, so that the bone's axes are the world's and a
    pose bone's `location` is a world displacement;
  - on the model, one vertex group "cage.<i>" per bone holding the bound weights w_i (>= 0), and
    an Armature modifier (vertex groups, no preserve volume) first in the stack;
  - a handler (depsgraph update and frame change) that copies the cage object's vertex
    displacements c'_i - c_i (world space, edit mode included) to the pose bones' locations.
Moving the cage object's vertices (or the object) moves the model. The Armature modifier divides
by the total weight, so truncated rows are renormalised as cagebake's top-K.
"""
import time

import bmesh
import bpy
import numpy as np

BONE_PREFIX = "cage."
MODIFIER_NAME = "cagebake cage"
CAGE_KEY = "cagebake_cage"  # armature object -> the cage object (an ID property)
REST_KEY = "cagebake_rest"  # armature object -> the rest cage, world space, flat (3V,)


def world_vertices(ob):
    """(V, 3) float64 world positions of a mesh object's own vertices (its edit mesh in Edit Mode)."""
    me = ob.data
    if ob.mode == "EDIT":
        bm = bmesh.from_edit_mesh(me)
        co = np.array([v.co[:] for v in bm.verts], dtype=np.float64).reshape(-1, 3)
    else:
        co = np.empty(len(me.vertices) * 3, dtype=np.float32)
        me.vertices.foreach_get("co", co)
        co = co.astype(np.float64).reshape(-1, 3)
    m = np.array(ob.matrix_world, dtype=np.float64)
    return co @ m[:3, :3].T + m[:3, 3]


def triangles(ob):
    """(T, 3) int64 vertex indices of a mesh object's faces, triangulated (loop triangles)."""
    me = ob.data
    me.calc_loop_triangles()
    tris = np.empty(len(me.loop_triangles) * 3, dtype=np.int32)
    me.loop_triangles.foreach_get("vertices", tris)
    return tris.astype(np.int64).reshape(-1, 3)


def _bone_length(rest):
    span = float(np.linalg.norm(rest.max(axis=0) - rest.min(axis=0))) if len(rest) else 1.0
    return max(0.02 * span, 1e-3)


def _make_armature(name, rest, collection):
    data = bpy.data.armatures.new(name)
    arm = bpy.data.objects.new(name, data)
    collection.objects.link(arm)
    view_layer = bpy.context.view_layer
    previous = view_layer.objects.active
    view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    length = _bone_length(rest)
    for i, c in enumerate(rest):
        bone = data.edit_bones.new(f"{BONE_PREFIX}{i}")
        bone.head = c
        bone.tail = (c[0], c[1] + length, c[2])
        bone.roll = 0.0
        bone.use_deform = True
    bpy.ops.object.mode_set(mode="OBJECT")
    view_layer.objects.active = previous
    data.display_type = "STICK"
    return arm


def _assign_weights(model, weights, bone_count):
    """One vertex group per bone; the bound rows (offsets, columns, values) as their weights.
    Blender has no bulk setter for vertex group weights: one VertexGroup.add per weight, group
    by group (~1.3 M calls for the Ogre: most of the rig's time, docs/blender.md)."""
    for g in [g for g in model.vertex_groups if g.name.startswith(BONE_PREFIX)]:
        model.vertex_groups.remove(g)
    groups = [model.vertex_groups.new(name=f"{BONE_PREFIX}{i}") for i in range(bone_count)]
    offsets, columns, values = (np.asarray(a) for a in weights)
    rows = np.repeat(np.arange(len(offsets) - 1, dtype=np.int64), np.diff(offsets.astype(np.int64)))
    keep = values > 0.0
    columns, rows, values = columns[keep], rows[keep], values[keep]
    order = np.argsort(columns, kind="stable")
    starts = np.searchsorted(columns[order], np.arange(bone_count + 1)).tolist()
    rows, values = rows[order].tolist(), values[order].tolist()
    for j, group in enumerate(groups):
        add = group.add
        for p, w in zip(rows[starts[j]:starts[j + 1]], values[starts[j]:starts[j + 1]]):
            add((p,), w, "REPLACE")


def build_rig(cage, model, weights, name=None):
    """Rigs `model` to `cage` with bound weights (a cagebake.Weights, or a tuple (offsets, columns,
    values, rest_cage (V, 3) world)); returns (armature object, seconds). Raises ValueError when
    the weights do not fit the objects (vertex counts) or hold negative weights."""
    t0 = time.perf_counter()
    if hasattr(weights, "offsets"):
        rows = (weights.offsets, weights.columns, weights.values)
        rest = np.asarray(weights.cage_vertices, dtype=np.float64)
    else:
        rows, rest = weights[:3], np.asarray(weights[3], dtype=np.float64)
    if len(rows[0]) - 1 != len(model.data.vertices):
        raise ValueError(f"{model.name}: the weights are for {len(rows[0]) - 1} points, the model has {len(model.data.vertices)} vertices")
    if len(rest) != len(cage.data.vertices):
        raise ValueError(f"{cage.name}: the weights are for a cage of {len(rest)} vertices, the object has {len(cage.data.vertices)}")
    if len(rows[2]) and float(np.min(rows[2])) < -1e-6:
        raise ValueError(f"{model.name}: weights below zero (mean value coordinates of a non-convex cage) cannot be vertex "
                         "group weights: use a point cache (cagebake deform --cache) and the Mesh Cache modifier")
    unrig(model)
    arm = _make_armature(name or f"{model.name} cage rig", rest, model.users_collection[0])
    arm[CAGE_KEY] = cage
    arm[REST_KEY] = rest.ravel().tolist()
    _assign_weights(model, rows, len(rest))
    mod = model.modifiers.new(MODIFIER_NAME, "ARMATURE")
    mod.object = arm
    mod.use_vertex_groups = True
    mod.use_bone_envelopes = False
    mod.use_deform_preserve_volume = False
    with bpy.context.temp_override(object=model):  # first in the stack: it deforms the bound rest points
        while model.modifiers.find(MODIFIER_NAME) > 0:
            bpy.ops.object.modifier_move_up(modifier=MODIFIER_NAME)
    model["cagebake_rig"] = arm
    sync_rig(arm)
    return arm, time.perf_counter() - t0


def unrig(model):
    """Removes a rig that build_rig made on `model` (modifier, vertex groups, armature)."""
    mod = model.modifiers.get(MODIFIER_NAME)
    if mod is not None:
        model.modifiers.remove(mod)
    for g in [g for g in model.vertex_groups if g.name.startswith(BONE_PREFIX)]:
        model.vertex_groups.remove(g)
    arm = model.get("cagebake_rig")
    if arm is not None and isinstance(arm, bpy.types.Object):
        data = arm.data
        bpy.data.objects.remove(arm)
        if data is not None and data.users == 0:
            bpy.data.armatures.remove(data)
    if "cagebake_rig" in model:
        del model["cagebake_rig"]


def sync_rig(arm):
    """Copies the cage's displacements to the pose bones; True when a bone moved (then the
    armature is tagged for evaluation). A cage whose vertex count changed is left alone."""
    cage = arm.get(CAGE_KEY)
    if cage is None or cage.type != "MESH":
        return False
    rest = np.asarray(arm[REST_KEY], dtype=np.float64).reshape(-1, 3)
    try:
        posed = world_vertices(cage)
    except ReferenceError:
        return False
    if posed.shape != rest.shape:
        return False
    d = (posed - rest).astype(np.float32).ravel()
    bones = arm.pose.bones
    current = np.empty(len(bones) * 3, dtype=np.float32)
    bones.foreach_get("location", current)
    if np.array_equal(current, d):
        return False  # also ends the update the tag below starts
    bones.foreach_set("location", d)
    arm.update_tag(refresh={"DATA"})
    return True


def sync_all(scene=None, *_):
    for ob in (scene.objects if scene is not None else bpy.data.objects):
        if ob.type == "ARMATURE" and CAGE_KEY in ob:
            sync_rig(ob)


@bpy.app.handlers.persistent
def _on_update(scene, depsgraph=None):
    sync_all(scene)


def register_handlers():
    for handlers in (bpy.app.handlers.depsgraph_update_post, bpy.app.handlers.frame_change_post):
        if _on_update not in handlers:
            handlers.append(_on_update)


def unregister_handlers():
    for handlers in (bpy.app.handlers.depsgraph_update_post, bpy.app.handlers.frame_change_post):
        while _on_update in handlers:
            handlers.remove(_on_update)
