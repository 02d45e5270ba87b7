"""Synthetic cages for the nightly suite: a tetrahedron, an octahedron, an L prism, a U prism
with limbs 0.05 apart, a comb with a 0.004-wide tooth and a subdivided icosahedron, each with a
model (points inside, deterministic) and a pose (a twist about z plus a bend)."""
import math
import os
import random


def extrude(poly, h):
    n = len(poly)
    v = [(x, y, 0.0) for x, y in poly] + [(x, y, h) for x, y in poly]
    f = []
    # caps by ear clipping of the (simple, counter-clockwise) polygon
    idx = list(range(n))

    def area2(a, b, c):
        return (poly[b][0] - poly[a][0]) * (poly[c][1] - poly[a][1]) - (poly[b][1] - poly[a][1]) * (poly[c][0] - poly[a][0])

    def inside(p, a, b, c):
        # inclusive: a vertex on the ear's edge blocks it (the L's (1, 1) lies on the diagonal
        # (0, 2)-(2, 0); clipping that ear gave cap triangles that overlap, i.e. a folded cage)
        return area2(a, b, p) >= 0 and area2(b, c, p) >= 0 and area2(c, a, p) >= 0

    tris = []
    while len(idx) > 3:
        for k in range(len(idx)):  # the polygons here have no three collinear vertices
            a, b, c = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            if area2(a, b, c) <= 0 or any(inside(p, a, b, c) for p in idx if p not in (a, b, c)):
                continue
            tris.append((a, b, c))
            idx.pop(k)
            break
    tris.append(tuple(idx))
    for a, b, c in tris:
        f.append((a, c, b))          # bottom, facing -z
        f.append((a + n, b + n, c + n))  # top
    for i in range(n):
        j = (i + 1) % n
        f.append((i, j, j + n))
        f.append((i, j + n, i + n))
    return v, f


def icosphere(sub):
    g = (1 + 5 ** 0.5) / 2
    v = [(-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g), (0, -1, -g), (0, 1, -g),
         (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    norm = lambda p: tuple(x / math.sqrt(sum(y * y for y in p)) for x in p)
    v = [norm(p) for p in v]
    for _ in range(sub):
        mid = {}

        def m(a, b):
            k = (min(a, b), max(a, b))
            if k not in mid:
                v.append(norm(tuple((v[a][i] + v[b][i]) / 2 for i in range(3))))
                mid[k] = len(v) - 1
            return mid[k]
        nf = []
        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return v, f


def winding(v, f, p):
    total = 0.0
    for a, b, c in f:
        A = [v[a][i] - p[i] for i in range(3)]
        B = [v[b][i] - p[i] for i in range(3)]
        C = [v[c][i] - p[i] for i in range(3)]
        la, lb, lc = (math.sqrt(sum(x * x for x in X)) for X in (A, B, C))
        det = A[0] * (B[1] * C[2] - B[2] * C[1]) - A[1] * (B[0] * C[2] - B[2] * C[0]) + A[2] * (B[0] * C[1] - B[1] * C[0])
        dot = lambda X, Y: sum(x * y for x, y in zip(X, Y))
        total += 2 * math.atan2(det, la * lb * lc + dot(A, B) * lc + dot(B, C) * la + dot(C, A) * lb)
    return total / (4 * math.pi)


def write_obj(path, v, f=()):
    with open(path, "w") as out:
        for p in v:
            out.write("v %.17g %.17g %.17g\n" % p)
        for t in f:
            out.write("f %d %d %d\n" % tuple(i + 1 for i in t))


def box(size):
    """The box [0, size[0]] x [0, size[1]] x [0, size[2]]: 8 vertices and 12 outward triangles
    (each face's quad split along its first diagonal)."""
    v = [(x * size[0], y * size[1], z * size[2]) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return v, [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]


def box_obj(path, size):
    """Writes box(size) as an OBJ and returns its vertices."""
    v, f = box(size)
    write_obj(path, v, f)
    return v


def cages():
    tet = ([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)], [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)])
    octa = ([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)],
            [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)])
    return [("tetrahedron", tet), ("octahedron", octa),
            ("l_prism", extrude([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], 0.8)),
            ("u_prism", extrude([(0, 0), (2.05, 0), (2.05, 2), (1.05, 2), (1.05, 0.5), (1.0, 0.5), (1.0, 2), (0, 2)], 1.0)),
            ("thin_comb", extrude([(0, 0), (2, 0), (2, 0.49), (1.002, 0.5), (1.002, 1.8), (0.998, 1.8), (0.998, 0.5), (0, 0.49)], 0.6)),
            ("icosphere", icosphere(2))]


def write_all(out):
    os.makedirs(out, exist_ok=True)
    entries = []
    for name, (v, f) in cages():
        rnd = random.Random(name)
        lo = [min(p[k] for p in v) for k in range(3)]
        hi = [max(p[k] for p in v) for k in range(3)]
        pts = []
        while len(pts) < 400:
            p = tuple(lo[k] + (hi[k] - lo[k]) * rnd.random() for k in range(3))
            # The comb's tooth (0.26 voxel wide at 128) holds no samples: models go in its base.
            if name == "thin_comb" and p[1] > 0.45:
                continue
            if winding(v, f, p) > 0.5:
                pts.append(p)
        zc = (lo[2] + hi[2]) / 2

        def pose(p):
            t = 0.4 * (p[2] - zc) / max(hi[2] - lo[2], 1e-9)
            x, y = p[0] * math.cos(t) - p[1] * math.sin(t), p[0] * math.sin(t) + p[1] * math.cos(t)
            return (x + 0.1 * (p[2] - lo[2]) ** 2, y, 1.05 * p[2])
        cage, model, posed = (os.path.join(out, name + s) for s in ("_cage.obj", ".xyz", "_posed.obj"))
        write_obj(cage, v, f)
        with open(model, "w") as m:
            m.writelines("%.17g %.17g %.17g\n" % p for p in pts)
        write_obj(posed, [pose(p) for p in v], f)
        entries.append(("synthetic_" + name, cage, model, posed))
    return entries
