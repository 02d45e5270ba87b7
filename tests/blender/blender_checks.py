"""Runs inside Blender (blender -b --factory-startup --python blender_checks.py -- CASE ARGS...):
the Blender half of tests/blender/test_blender.py, which compares what is written here with
`cagebake deform`. Every case writes float64 .npy arrays of evaluated (deformed) vertex positions
in the input model's vertex order and coordinates, and a JSON summary, into OUT.

  gltf ADDON_DIR GLB FRAMES_JSON OUT
                                    import the .glb (the add-on's importer), set each frame,
                                    read the evaluated skinned mesh; glTF +Y up is converted back
  live ADDON_DIR BAKE|mvc MODEL CAGE POSES_JSON OUT
                                    the add-on (from ADDON_DIR) binds MODEL to CAGE (objects made
                                    here from the OBJ files, vertex order kept) and rigs it; then
                                    each posed cage is set as the cage object's vertex positions
  cache MODEL PC2 FRAMES_JSON OUT   the Mesh Cache modifier plays the .pc2 at each frame
  zip ZIP CAGE MODEL OUT            installs the add-on from the zip (into BLENDER_USER_SCRIPTS),
                                    enables it, runs its operators: bake, bind, move one cage vertex
"""
import json
import os
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import cli_harness  # noqa: E402


def args():
    argv = sys.argv
    return argv[argv.index("--") + 1:] if "--" in argv else []


def read_obj(path):
    """Vertices as an (N, 3) float64 array and 0-based faces (cli_harness.read_obj)."""
    verts, faces = cli_harness.read_obj(path)
    return np.array(verts, dtype=np.float64), faces


def object_from_obj(path, name):
    """A mesh object with the OBJ's vertices in file order (no axis conversion), at the identity."""
    verts, faces = read_obj(path)
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts.tolist(), [], faces)
    me.update()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def evaluated(ob):
    """(N, 3) float64 world positions of the evaluated mesh."""
    dg = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg)
    me = ev.to_mesh()
    co = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    m = np.array(ev.matrix_world, dtype=np.float64)
    ev.to_mesh_clear()
    co = co.astype(np.float64).reshape(-1, 3)
    return co @ m[:3, :3].T + m[:3, 3]


def clear_scene():
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)


def case_gltf(addon_dir, glb, frames_json, out):
    clear_scene()
    load_addon(addon_dir)
    frames = json.loads(frames_json)
    bpy.ops.cagebake.import_glb(filepath=glb)
    meshes = [ob for ob in bpy.data.objects if ob.type == "MESH"]
    assert len(meshes) == 1, [ob.name for ob in bpy.data.objects]
    scene = bpy.context.scene
    summary = {"objects": sorted(ob.type for ob in bpy.data.objects), "fps": scene.render.fps, "frames": []}
    for k, frame in enumerate(frames):
        scene.frame_set(frame)
        p = evaluated(meshes[0])
        # glTF (x, y, z) is Blender (x, -z, y): back to the file's axes.
        np.save(os.path.join(out, f"pose{k}.npy"), np.stack([p[:, 0], p[:, 2], -p[:, 1]], axis=1))
        summary["frames"].append(frame)
    json.dump(summary, open(os.path.join(out, "summary.json"), "w"))


def load_addon(addon_dir):
    sys.path.insert(0, addon_dir)
    import cagebake_blender
    cagebake_blender.register()
    return cagebake_blender


def case_live(addon_dir, source, model_path, cage_path, poses_json, out):
    clear_scene()
    addon = load_addon(addon_dir)
    model = object_from_obj(model_path, "model")
    cage = object_from_obj(cage_path, "cage")
    s = bpy.context.scene.cagebake
    s.cage = cage
    s.method = "MVC" if source == "mvc" else "HARMONIC"
    if source != "mvc":
        s.bake_path = source
    bpy.context.view_layer.objects.active = model
    # What the Bind operator does (the zip case runs the operator itself), timed in two parts.
    # Wall and CPU seconds (process_time: every thread of this Blender, which is idle but for us).
    t, c = time.perf_counter(), time.process_time()
    weights = addon.ops.bind_weights(addon.module_path.load_cagebake(), cage, model, s.method, s.bake_path)
    bind_seconds, bind_cpu = time.perf_counter() - t, time.process_time() - c
    c = time.process_time()
    _, rig_seconds = addon.rig.build_rig(cage, model, weights)
    rig_cpu = time.process_time() - c
    addon.rig.register_handlers()
    summary = {"bind_seconds": bind_seconds, "rig_seconds": rig_seconds, "bind_cpu_seconds": bind_cpu,
               "rig_cpu_seconds": rig_cpu,
               "groups": len(model.vertex_groups), "bones": len(model["cagebake_rig"].data.bones),
               "modifiers": [m.type for m in model.modifiers]}
    update_seconds = []
    for k, pose_path in enumerate(json.loads(poses_json)):
        posed, _ = read_obj(pose_path)
        t = time.perf_counter()
        cage.data.vertices.foreach_set("co", posed.astype(np.float32).ravel())
        cage.data.update()
        # The handler runs after this update (depsgraph_update_post) and tags the armature; the
        # second update evaluates the posed armature and the model, as the viewport's next redraw.
        bpy.context.view_layer.update()
        bpy.context.view_layer.update()
        p = evaluated(model)
        update_seconds.append(time.perf_counter() - t)
        np.save(os.path.join(out, f"pose{k}.npy"), p)
    summary["update_seconds"] = update_seconds
    json.dump(summary, open(os.path.join(out, "summary.json"), "w"))


def case_cache(model_path, pc2, frames_json, out):
    clear_scene()
    model = object_from_obj(model_path, "model")
    mod = model.modifiers.new("cache", "MESH_CACHE")
    mod.cache_format = "PC2"
    mod.filepath = pc2
    mod.frame_start = 0.0  # cache frame k plays at scene frame k
    scene = bpy.context.scene
    for k, frame in enumerate(json.loads(frames_json)):
        scene.frame_set(frame)
        np.save(os.path.join(out, f"pose{k}.npy"), evaluated(model))
    json.dump({"frames": json.loads(frames_json)}, open(os.path.join(out, "summary.json"), "w"))


def case_zip(zip_path, cage_path, model_path, out):
    clear_scene()
    bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
    bpy.ops.preferences.addon_enable(module="cagebake_blender")
    cage = object_from_obj(cage_path, "cage")
    model = object_from_obj(model_path, "model")
    s = bpy.context.scene.cagebake
    s.cage = cage
    s.bake_path = os.path.join(out, "cage.vdb")
    s.resolution = 24
    bpy.context.view_layer.objects.active = cage
    assert bpy.ops.cagebake.bake_cage() == {"FINISHED"}
    assert os.path.isfile(s.bake_path)
    bpy.context.view_layer.objects.active = model
    s.weights_path = os.path.join(out, "model.cbw")
    assert bpy.ops.cagebake.bind() == {"FINISHED"}
    rest = evaluated(model)
    cage.data.vertices[0].co.x += 0.25
    cage.data.update()
    bpy.context.view_layer.update()
    bpy.context.view_layer.update()
    np.save(os.path.join(out, "rest.npy"), rest)
    np.save(os.path.join(out, "moved.npy"), evaluated(model))
    posed = np.empty(len(cage.data.vertices) * 3, dtype=np.float32)
    cage.data.vertices.foreach_get("co", posed)
    np.save(os.path.join(out, "posed_cage.npy"), posed.astype(np.float64).reshape(-1, 3))
    import addon_utils
    json.dump({"enabled": addon_utils.check("cagebake_blender")[1],
               "installed_in": os.path.dirname(os.path.dirname(sys.modules["cagebake_blender"].__file__))},
              open(os.path.join(out, "summary.json"), "w"))


def main():
    a = args()
    cases = {"gltf": case_gltf, "live": case_live, "cache": case_cache, "zip": case_zip}
    try:
        cases[a[0]](*a[1:])
    except Exception:
        import traceback
        traceback.print_exc()
        sys.stdout.flush()
        os._exit(1)  # Blender would otherwise exit 0 after a failed --python script
    sys.stdout.flush()
    os._exit(0)


main()
