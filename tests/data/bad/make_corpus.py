#!/usr/bin/python3
"""Regenerates the bad-input corpus in this folder (tests/data/bad/README.md).

Usage: /usr/bin/python3 tests/data/bad/make_corpus.py build/bin/cagebake

Text and mesh files are written directly; damaged weights files and bakes are made by running
the given cagebake binary on a unit cube and then cutting or flipping bytes (deterministic).
"""
import os
import random
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_F = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4),
          (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]
TET_V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TET_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def obj(vs, fs):
    return "".join("v %r %r %r\n" % tuple(map(float, v)) for v in vs) + \
        "".join("f " + " ".join(str(i + 1) for i in f) + "\n" for f in fs)


def off(vs, fs):
    return "OFF\n%d %d 0\n" % (len(vs), len(fs)) + "".join("%r %r %r\n" % tuple(map(float, v)) for v in vs) + \
        "".join("%d %s\n" % (len(f), " ".join(map(str, f))) for f in fs)


def write(name, data):
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


def strip_table(b):
    """The bake without its table section: the bytes up to the last grid's end (from the OpenVDB
    grid table), with cagebake.table renamed so that no reader looks for the section."""
    at = 8 + 4 + 4 + 4 + 1 + 36  # magic, file version, library version, offsets flag, UUID

    def u32():
        nonlocal at
        at += 4
        return int.from_bytes(b[at - 4:at], "little")

    def skip():  # a length-prefixed string
        nonlocal at
        n = u32()
        at += n

    for _ in range(u32()):  # file metadata: name, type, value
        for _ in range(3):
            skip()
    end = 0
    for _ in range(u32()):  # grid descriptors: name, type, instance parent, 3 offsets
        for _ in range(3):
            skip()
        end = int.from_bytes(b[at + 16:at + 24], "little")
        at = end
    return b[:end].replace(b"cagebake.table", b"cagebake.tabl_")


def main():
    binary = sys.argv[1]
    rnd = random.Random(20261212)
    # --- cages (meshes) ---
    write("empty.obj", "")
    write("garbage.obj", bytes(rnd.randrange(256) for _ in range(4096)))
    write("garbage.off", b"OFF\n" + bytes(rnd.randrange(256) for _ in range(512)))
    write("not_a_mesh.obj", "hello world\nthis is not a mesh\n")
    write("open_cube.obj", obj(CUBE_V, CUBE_F[:-1]))
    fin_v = CUBE_V + [(0.5, 0.5, 2.0)]
    write("fin_edge.obj", obj(fin_v, CUBE_F + [(4, 5, 8), (5, 4, 8)]))  # edge (4, 5) in 4 triangles
    bowtie_v = TET_V + [(0, 0, 0)]
    bowtie_v = TET_V + [(-1, 0, 0), (0, -1, 0), (0, 0, -1)]
    write("bowtie_vertex.obj", obj(bowtie_v, TET_F + [(0, 4, 5), (0, 6, 4), (0, 5, 6), (4, 6, 5)]))
    twisted = list(CUBE_F)
    twisted[3] = (twisted[3][0], twisted[3][2], twisted[3][1])
    write("twisted.obj", obj(CUBE_V, twisted))
    write("inward.obj", obj(CUBE_V, [(a, c, b) for (a, b, c) in CUBE_F]))
    # An L prism whose caps were ear-clipped through the re-entrant vertex (1, 1): cap triangles
    # (5, 2, 1) and (2, 5, 3) overlap in z = 0 (closed, manifold, oriented, but folded).
    l_v = [(x, y, z) for z in (0.0, 0.8) for (x, y) in [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]]
    l_cap = [(5, 1, 0), (5, 2, 1), (3, 5, 4), (2, 5, 3)]
    l_f = l_cap + [(a + 6, c + 6, b + 6) for (a, b, c) in l_cap]
    l_f += [t for i in range(6) for t in ((i, (i + 1) % 6, (i + 1) % 6 + 6), (i, (i + 1) % 6 + 6, i + 6))]
    write("folded_cap.obj", obj(l_v, l_f))
    # Two closed, outward cubes, the second shifted by half an edge: their faces cross.
    write("crossing_shells.obj", obj(CUBE_V + [(x + 0.5, y + 0.5, z + 0.5) for (x, y, z) in CUBE_V],
                                     CUBE_F + [(a + 8, b + 8, c + 8) for (a, b, c) in CUBE_F]))
    write("sliver.obj", obj(TET_V + [(2, 0, 0)], [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3), (0, 1, 4)]))
    write("repeated_index.off", off(TET_V, [(0, 2, 1), (0, 1, 3), (0, 3, 3), (1, 2, 3)]))
    write("two_vertex_face.obj", obj(TET_V, [(0, 2, 1), (0, 1, 3), (0, 3), (1, 2, 3)]))
    write("dangling_index.obj", obj(TET_V, [(0, 2, 1), (0, 1, 3), (0, 3, 9), (1, 2, 3)]))
    write("three_vertices.obj", obj(TET_V[:3], [(0, 1, 2), (0, 2, 1)]))
    write("coincident.obj", obj([(1, 1, 1)] * 4, TET_F))
    # A valid cage too small to bake: voxels below OpenVDB's smallest transform scale.
    write("tiny_cube.obj", obj([tuple(1e-5 * c for c in v) for v in CUBE_V], CUBE_F))
    write("nan_vertex.obj", obj(TET_V, TET_F).replace("v 0.0 1.0 0.0", "v 0.0 nan 0.0"))
    write("inf_vertex.off", off(TET_V, TET_F).replace("0.0 0.0 1.0", "0.0 0.0 inf"))
    write("ten_million_faces.off", "OFF\n8 10000000 0\n" + "".join("%d %d %d\n" % v for v in CUBE_V) + "3 0 2 1\n")
    ply_header = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n" \
                 "element face %d\nproperty list uchar int vertex_indices\nend_header\n"
    ply_faces = "".join("3 %d %d %d\n" % f for f in TET_F)
    write("nan_vertex.ply", ply_header % 4 + "0 0 0\n1 0 0\n0 nan 0\n0 0 1\n" + ply_faces)
    write("ten_million_faces.ply", ply_header % 10000000 + "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n")
    stl = b"\0" * 80 + struct.pack("<I", len(TET_F))
    for i, f in enumerate(TET_F):
        corners = [TET_V[k] for k in f]
        if i == 2:
            corners[1] = (0.0, float("inf"), 0.0)
        stl += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *c) for c in corners) + b"\0\0"
    write("inf_vertex.stl", stl)
    write("ten_million_faces.stl", b"\0" * 80 + struct.pack("<I", 10000000) + b"\0" * 50)
    write("cage.foo", obj(TET_V, TET_F))
    # --- models and posed cages (point lists / meshes) ---
    write("nan_point.xyz", "0.5 0.5 0.5\n0.25 nan 0.5\n")
    write("inf_point.obj", "v 0.5 0.5 0.5\nv 0.2 0.2 -inf\n")
    write("bad_line.xyz", "0.5 0.5 0.5\n0.25 0.25 0.25\n0.1 0.2\n")
    write("empty.xyz", "# nothing here\n")
    write("posed_nan.obj", obj(CUBE_V, CUBE_F).replace("v 1.0 1.0 1.0", "v 1.0 nan 1.0"))
    write("posed_other_topology.obj", obj(CUBE_V, [(a, b, c) for (a, b, c) in CUBE_F[:10]] + [(2, 3, 6), (3, 7, 6)]))
    write("posed_tetrahedron.obj", obj(TET_V, TET_F))
    # What the forgiving OBJ reader still refuses (docs/formats.md "What the OBJ reader skips"):
    # malformed statements cagebake uses, and lines that are not text, even among skippable ones.
    write("v_two_values.obj", "# a count line is skipped, the short v is not\n4 4 0\n" + obj(TET_V, TET_F).replace("v 0.0 0.0 1.0", "v 0.0 1.0"))
    write("f_bad_corner.obj", "curv 0 1 1 2\n" + obj(TET_V, TET_F).replace("f 1 2 4", "f 1 2 x"))
    write("binary_line.obj", "vp 0.5 0.5\n" + obj(TET_V, TET_F) + "\x01\x7f 3 4\n")
    # Posed cages that reorder nothing but change the topology: a face turned inside out, and
    # the cube with two vertices renumbered (posed_cage.h).
    write("posed_reversed_face.obj", obj(CUBE_V, CUBE_F[:-1] + [(3, 7, 4)]))
    write("posed_renumbered.obj", obj([CUBE_V[6]] + CUBE_V[1:6] + [CUBE_V[0]] + CUBE_V[7:],
                                      [tuple(6 if i == 0 else 0 if i == 6 else i for i in f) for f in CUBE_F]))

    # --- damaged weights files and bakes, from real ones ---
    tmp = tempfile.mkdtemp()
    try:
        cube, model = os.path.join(tmp, "cube.obj"), os.path.join(tmp, "model.xyz")
        open(cube, "w").write(obj(CUBE_V, CUBE_F))
        open(model, "w").write("0.5 0.5 0.5\n0.25 0.75 0.3\n0.9 0.1 0.6\n")
        weights, bake = os.path.join(tmp, "w.cbw"), os.path.join(tmp, "b.vdb")
        subprocess.run([binary, "bind", cube, model, "-o", weights, "--method", "mvc", "--quiet"], check=True)
        subprocess.run([binary, "bake", cube, "-o", bake, "--resolution", "8", "--quiet"], check=True)
        w = open(weights, "rb").read()
        write("truncated.cbw", w[: len(w) // 2])
        write("header_only.cbw", w[:40])
        flipped = bytearray(w)
        flipped[len(w) // 2] ^= 0x10
        write("bit_flipped.cbw", bytes(flipped))
        write("empty.cbw", b"")
        write("text.cbw", "this is not a weights file\n")
        write("wrong_magic.cbw", b"XXXXXXXX" + w[8:])
        b = open(bake, "rb").read()
        # The table section after the grids (docs/formats.md "Table section"): damaged there, a
        # bind fails on its checksum or footer; the cases below that damage the grids use the
        # bake without it (an older bake's layout, which is read from its grids).
        if b[-32:-24] == b"CBKTEND1":
            start = int.from_bytes(b[-24:-16], "little")
            tflip = bytearray(b)
            tflip[start + 4096 + 10] ^= 0x04  # a weight of the first row
            write("table_bit_flipped.vdb", bytes(tflip))
            write("table_truncated.vdb", b[:-1])
            b = strip_table(b)
        write("truncated.vdb", b[: len(b) // 3])
        write("empty.vdb", b"")
        write("garbage.vdb", bytes(rnd.randrange(256) for _ in range(2048)))
        vflip = bytearray(b)
        vflip[len(b) - 200] ^= 0x01  # inside the last grid's compressed values
        write("bit_flipped.vdb", bytes(vflip))
        # A valid OpenVDB file whose metadata is someone else's: every "cagebake." key renamed.
        write("no_cagebake_metadata.vdb", b.replace(b"cagebake.", b"otherapp."))
        # A cage vertex in the metadata text changed: its fingerprint no longer matches.
        k = b.find(b"cagebake.cage_vertices")
        j = b.find(b"\n1 0 0\n", k)
        if j < 0:
            j = b.find(b"1 0 0", k)
        wrong = bytearray(b)
        wrong[j + 1] = ord("7")
        write("wrong_cage.vdb", bytes(wrong))
        # The same vertex's first byte made non-ASCII: the message must escape it.
        binary_byte = bytearray(b)
        binary_byte[j + 1] = 0xB0
        write("non_ascii_metadata.vdb", bytes(binary_byte))
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
