"""Reader for cagebake binary weights files (format version 1; see docs/formats.md).

Uses only numpy and the Python standard library. The checks mirror the C++ reader
(grids/src/weights_file.cpp): magic, version, method, plausible counts, exact file size,
CRC-32, index ranges, offsets and finiteness. Every failure raises ValueError naming the
file and what is wrong.

    import cagebake_weights as cbw
    w = cbw.read_weights("model.cbw")
    W = cbw.dense_vertex_weights(w)      # (P, V)
    x = W @ w["cage_vertices"]           # mean value: reproduces w["points"]
"""

import struct
import zlib

import numpy as np

MAGIC = b"CAGEBKWT"
FORMAT_VERSION = 1
HEADER_BYTES = 96
TRAILER_BYTES = 4
METHODS = {0: "harmonic", 1: "mvc", 2: "green", 3: "pmvc"}
MAX_COUNT = 1 << 40  # larger counts are corrupt headers

# Point flags (point_flags values).
POINT_INSIDE = 0
POINT_EXTENDED = 1       # outside the cage, coordinates from an outside policy
POINT_NEAR_SURFACE = 2   # within the near-surface band of the cage

# magic, version, method, 7 counts, fingerprint, reserved: 8+4+4+56+16+8 = 96 bytes.
_HEADER = struct.Struct("<8sII7Q16sQ")
assert _HEADER.size == HEADER_BYTES
_COUNT_NAMES = ("cage_vertices", "cage_triangles", "points", "faces",
                "face_indices", "vertex_nonzeros", "face_nonzeros")


def _body_bytes(c):
    V, T, P = c["cage_vertices"], c["cage_triangles"], c["points"]
    F, I = c["faces"], c["face_indices"]
    NV, NF = c["vertex_nonzeros"], c["face_nonzeros"]
    return (24 * V + 12 * T + 24 * P + 4 * (F + 1) + 4 * I
            + 8 * (P + 1) + 12 * NV + 8 * (P + 1) + 12 * NF + P)


def _fail(path, what):
    raise ValueError("%s: corrupt weights file: %s" % (path, what))


def _check_rows(path, name, offsets, columns, values, column_limit):
    if offsets[0] != 0 or offsets[-1] != len(values):
        _fail(path, "%s row offsets do not cover the values" % name)
    bad = np.nonzero(np.diff(offsets.astype(np.int64)) < 0)[0]
    if bad.size:
        _fail(path, "%s row offsets decrease at row %d" % (name, bad[0]))
    bad = np.nonzero(columns >= column_limit)[0]
    if bad.size:
        _fail(path, "%s column %d is out of range" % (name, int(columns[bad[0]])))
    bad = np.nonzero(~np.isfinite(values))[0]
    if bad.size:
        _fail(path, "%s value %d is not finite" % (name, bad[0]))


def read_weights(path):
    """Reads a binary weights file into a dict of numpy arrays (little-endian dtypes).

    Keys: format_version, method ("harmonic", "mvc", "green" or "pmvc"), cage_vertices (V,3) f8,
    cage_triangles (T,3) u4, cage_fingerprint (16 hex digits), points (P,3) f8,
    face_offsets (F+1,) u4, face_indices (I,) u4, vertex_weights and face_weights as
    (offsets (P+1,) u8, columns (NNZ,) u4, values (NNZ,) f8) compressed sparse rows,
    point_flags (P,) u1. Raises ValueError for anything but a valid version-1 file.
    """
    path = str(path)
    with open(path, "rb") as f:  # OSError (missing, unreadable) propagates as is
        data = bytearray(f.read())
    size = len(data)
    if size == 0:
        raise ValueError("%s: empty file: not a cagebake weights file" % path)
    if size < HEADER_BYTES + TRAILER_BYTES:
        _fail(path, "too short for the header")
    fields = _HEADER.unpack_from(data, 0)
    magic, version, method = fields[0], fields[1], fields[2]
    counts = dict(zip(_COUNT_NAMES, fields[3:10]))
    fingerprint = fields[10]
    if magic != MAGIC:
        raise ValueError("%s: not a cagebake weights file (bad magic)" % path)
    if version != FORMAT_VERSION:
        raise ValueError("%s: unsupported weights format version %d (this reader reads version %d)"
                         % (path, version, FORMAT_VERSION))
    if method not in METHODS:
        _fail(path, "unknown method %d" % method)
    for name in _COUNT_NAMES:
        if counts[name] > MAX_COUNT:
            _fail(path, "implausible count %d in the header" % counts[name])
    expected = HEADER_BYTES + _body_bytes(counts) + TRAILER_BYTES
    if expected != size:
        _fail(path, "size is %d bytes but the header describes %d (truncated or damaged)" % (size, expected))
    (stored,) = struct.unpack_from("<I", data, size - TRAILER_BYTES)
    if zlib.crc32(memoryview(data)[:size - TRAILER_BYTES]) & 0xFFFFFFFF != stored:
        _fail(path, "checksum mismatch (the file was modified or damaged)")

    pos = HEADER_BYTES

    def take(dtype, count, shape=None):
        nonlocal pos
        dt = np.dtype(dtype)
        a = np.frombuffer(data, dtype=dt, count=count, offset=pos)
        pos += dt.itemsize * count
        return a.reshape(shape) if shape is not None else a

    V, T, P = counts["cage_vertices"], counts["cage_triangles"], counts["points"]
    F, I = counts["faces"], counts["face_indices"]
    w = {"format_version": version, "method": METHODS[method]}
    w["cage_vertices"] = take("<f8", 3 * V, (V, 3))
    w["cage_triangles"] = take("<u4", 3 * T, (T, 3))
    w["cage_fingerprint"] = bytes(fingerprint).decode("ascii", errors="replace")
    w["points"] = take("<f8", 3 * P, (P, 3))
    w["face_offsets"] = take("<u4", F + 1)
    w["face_indices"] = take("<u4", I)
    for key, nnz in (("vertex_weights", counts["vertex_nonzeros"]), ("face_weights", counts["face_nonzeros"])):
        offsets = take("<u8", P + 1)
        columns = take("<u4", nnz)
        values = take("<f8", nnz)
        w[key] = (offsets, columns, values)
    w["point_flags"] = take("u1", P)
    assert pos == size - TRAILER_BYTES

    if not np.all(np.isfinite(w["cage_vertices"])):
        _fail(path, "non-finite cage vertex")
    if T and int(w["cage_triangles"].max()) >= V:
        _fail(path, "cage triangle references a missing vertex")
    if not np.all(np.isfinite(w["points"])):
        _fail(path, "non-finite model point")
    fo = w["face_offsets"]
    if fo[0] != 0 or fo[-1] != I:
        _fail(path, "model face offsets do not cover the face indices")
    if F and np.any(fo[1:].astype(np.int64) < fo[:-1].astype(np.int64) + 3):
        _fail(path, "model face with fewer than 3 vertices")
    if I and int(w["face_indices"].max()) >= P:
        _fail(path, "model face references a missing point")
    _check_rows(path, "vertex weight", *w["vertex_weights"], column_limit=V)
    _check_rows(path, "face weight", *w["face_weights"], column_limit=T)
    if w["method"] != "green" and counts["face_nonzeros"] != 0:
        _fail(path, "face weights in a non-Green file")
    return w


def _dense(rows, columns_count):
    offsets, columns, values = rows
    n = len(offsets) - 1
    out = np.zeros((n, columns_count), dtype=np.float64)
    row_of = np.repeat(np.arange(n), np.diff(offsets.astype(np.int64)))
    np.add.at(out, (row_of, columns), values)  # the writer never repeats a column in a row
    return out


def dense_vertex_weights(w):
    """(P, V) dense vertex weights (w, lambda or omega); zeros where the file stores none."""
    return _dense(w["vertex_weights"], len(w["cage_vertices"]))


def dense_face_weights(w):
    """(P, T) dense face weights (psi; all zero unless the method is green)."""
    return _dense(w["face_weights"], len(w["cage_triangles"]))


def _fnv1a64(chunks):
    h = 0xCBF29CE484222325
    for chunk in chunks:
        for byte in chunk:
            h = ((h ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return "%016x" % h


def cage_fingerprint(vertices, triangles):
    """FNV-1a 64 of b"cagebake-cage-v1", #V, #T (u64), the triangle indices (u4), then the
    vertex coordinates (f8), all little-endian: equals the C++ cageFingerprint()."""
    v = np.ascontiguousarray(vertices, dtype="<f8").reshape(-1, 3)
    t = np.ascontiguousarray(triangles, dtype="<u4").reshape(-1, 3)
    return _fnv1a64([b"cagebake-cage-v1", struct.pack("<QQ", len(v), len(t)), t.tobytes(), v.tobytes()])


def topology_fingerprint(vertex_count, triangles):
    """FNV-1a 64 of b"cagebake-topo-v1", #V, #T (u64) and the triangle indices (u4)."""
    t = np.ascontiguousarray(triangles, dtype="<u4").reshape(-1, 3)
    return _fnv1a64([b"cagebake-topo-v1", struct.pack("<QQ", int(vertex_count), len(t)), t.tobytes()])


def face_list(w):
    """The model's faces as a list of index arrays (polygons kept as in the model file)."""
    fo, fi = w["face_offsets"], w["face_indices"]
    return [fi[fo[f]:fo[f + 1]] for f in range(len(fo) - 1)]


if __name__ == "__main__":
    import sys
    for p in sys.argv[1:]:
        w = read_weights(p)
        print("%s: %s, %d cage vertices, %d cage triangles, %d points, fingerprint %s"
              % (p, w["method"], len(w["cage_vertices"]), len(w["cage_triangles"]),
                 len(w["points"]), w["cage_fingerprint"]))
