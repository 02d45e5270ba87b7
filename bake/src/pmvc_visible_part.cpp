// The visible part of one face, seen from one point (pmvc_point.h): contour arcs decide where
// visibility can change; rays decide what is seen where it cannot.
#include <algorithm>
#include <cmath>

#include "cage_occlusion.h"
#include "pmvc_point.h"

namespace cagebake {
namespace {

// A contour edge whose part inside a piece's cone is shorter than this fraction of it (one
// touching a corner of the piece) does not cut the piece.
constexpr double kIntervalTolerance = 1e-12;
// Midpoint subdivision stops here whatever the solid angle (4^-16 of a face).
constexpr int kMaxDepth = 16;
// A piece cut by at most this many contour arcs is split exactly into the cells of their planes;
// one cut by more is subdivided first (the cells grow as the square of the arcs).
constexpr int kSplitArcs = 4;

Vec3 centroid(const Vec3 p[3]) { return (1.0 / 3.0) * (p[0] + p[1] + p[2]); }

}  // namespace

bool PmvcPoint::visible(std::uint32_t t, const Vec3& target) {
  ++rays_;
  return !c_.occlusion_->occluded(x_, target, t);
}

double PmvcPoint::addTriangle(std::uint32_t t, const Vec3 p[3], const Vec3 bary[3], const detail::CornerFrame& f,
                              bool add) {
  // det(p0 - x, p1 - x, p2 - x) = 2 area h, the area signed in the face's plane: no cancellation
  // against x, and a piece keeps the sign of its face.
  const double twiceArea = dot(cross(p[1] - p[0], p[2] - p[0]), c_.cage_.normals[t]);
  double corner[3];
  detail::meanValueTriangle(f, twiceArea * ws_.height[t], corner);
  // Each corner is >= 0 in exact arithmetic (the mean vector of a spherical triangle lies in its
  // cone). On an ill-conditioned piece (a sliver fan triangle of a split cell, or x nearly in
  // its plane) the split over the corners is not: corners of +-1e-2 were seen on a sliver whose
  // whole integral is 1e-18. Their sum, the piece's integral, keeps its accuracy, so a piece with
  // a negative corner keeps that sum, spread over its positive corners; the spreading can move
  // at most twice the sum (in L1), which goes into the error bound.
  double raw[3], signedSum = 0.0, positive = 0.0;
  for (int k = 0; k < 3; ++k) {
    raw[k] = side_ * corner[k];
    signedSum += raw[k];
    positive += std::max(0.0, raw[k]);
  }
  const bool spread = positive > signedSum;  // some corner < 0
  const double scale = !spread ? 1.0 : signedSum > 0.0 ? signedSum / positive : 0.0;
  const Triangle& tri = c_.cage_.triangles[t];
  double sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double w = std::max(0.0, raw[k]) * scale;
    sum += w;
    if (add) {
      W_[tri[0]] += w * bary[k].x;
      W_[tri[1]] += w * bary[k].y;
      W_[tri[2]] += w * bary[k].z;
    }
  }
  if (add && spread) spread_ += 2.0 * sum;
  if (add) total_ += sum;
  return sum;
}

bool PmvcPoint::cuts(std::uint32_t t, std::uint32_t arc, const detail::CornerFrame& f) const {
  // Clip the contour edge A + s (B - A), s in [0, 1], to the piece's cone (three planes through x,
  // normals side * (u_k x u_k+1) pointing in), then ask whether what is left reaches in front of
  // t's plane (x's side): only there can it hide part of the piece. Touching the cone (an edge
  // from a corner of the piece going away from it) leaves an empty interval.
  const Vec3 a{ws_.fromX[arc], ws_.fromY[arc], ws_.fromZ[arc]};
  const Vec3 ab{ws_.alongX[arc], ws_.alongY[arc], ws_.alongZ[arc]};
  double g0s[3], g1s[3];
  for (int k = 0; k < 3; ++k) {
    g0s[k] = side_ * dot(f.edgeCross[k], a);  // g0 + s g1 >= 0 on the cone's side of plane k
    g1s[k] = side_ * dot(f.edgeCross[k], ab);
  }
  // Both ends outside one plane: empty (the interval below would come out empty for it), and
  // found without a division.
  for (int k = 0; k < 3; ++k)
    if (g0s[k] < 0.0 && g0s[k] + g1s[k] < 0.0) return false;
  double lo = 0.0, hi = 1.0;
  for (int k = 0; k < 3; ++k) {
    const double g0 = g0s[k], g1 = g1s[k];
    if (g1 == 0.0) {
      if (g0 < 0.0) return false;
      continue;
    }
    const double s = -g0 / g1;
    if (g1 > 0.0) lo = std::max(lo, s);
    else hi = std::min(hi, s);
    if (hi - lo <= kIntervalTolerance) return false;
  }
  const Vec3& n = c_.cage_.normals[t];
  const double h0 = side_ * (dot(n, a + lo * ab) + dot(n, x_) - c_.planeOffset_[t]);
  const double h1 = side_ * (dot(n, a + hi * ab) + dot(n, x_) - c_.planeOffset_[t]);
  return h0 < -c_.surfaceTolerance_ || h1 < -c_.surfaceTolerance_;
}

bool PmvcPoint::behind(std::uint32_t t, std::uint32_t arc) const {
  // Whatever hides part of t from x lies on x's side of t's plane; t's own edges lie in it.
  const std::uint32_t edge = ws_.contour[arc];
  const std::uint8_t inside = side_ > 0.0 ? 1 : 2;
  if (c_.edgeBeyond_[std::size_t(t) * c_.cage_.edges.size() + edge] & inside) return true;
  // The arc bounds t's visibility only where one of the edge's two faces hides t, which needs t
  // to reach beyond that face's plane as seen from x. For x inside, x is below the face it can
  // see and above the other (outside: the reverse).
  const std::array<std::uint32_t, 2>& faces = c_.edgeFaces_[edge];
  const std::size_t nt = c_.cage_.triangleCount();
  for (std::uint32_t f : faces) {
    const bool below = ws_.candidate[f] ? side_ > 0.0 : side_ < 0.0;  // x below f's plane
    // faceSide_ bit 0: t wholly below f's plane (or on it); bit 1: wholly above (or on it).
    if (!(c_.faceSide_[std::size_t(f) * nt + t] & (below ? 1 : 2))) return false;
  }
  return true;
}

namespace {
// A convex polygon on a face: corners and their barycentric coordinates on the face.
struct Cell {
  // Each plane adds at most one corner in exact arithmetic; rounding on nearly collinear corners
  // can add more, and a full cell drops them (a sliver's worth).
  static constexpr int kCapacity = 4 + 2 * kSplitArcs;
  // Unions: the corners stay uninitialised (a split's buffers would otherwise be zeroed each call).
  union {
    Vec3 p[kCapacity];
  };
  union {
    Vec3 bary[kCapacity];
  };
  int count = 0;
  Cell() {}
  void push(const Vec3& q, const Vec3& b) {
    if (count == kCapacity) return;
    p[count] = q;
    bary[count++] = b;
  }
};

// Splits `in` by the plane through x with normal e: the two sides (corners on the plane go to both).
void splitCell(const Cell& in, const Vec3& x, const Vec3& e, Cell& positive, Cell& negative) {
  double s[Cell::kCapacity];
  for (int k = 0; k < in.count; ++k) s[k] = dot(e, in.p[k] - x);
  positive.count = negative.count = 0;
  for (int k = 0; k < in.count; ++k) {
    const int k1 = (k + 1) % in.count;
    if (s[k] >= 0.0) positive.push(in.p[k], in.bary[k]);
    if (s[k] <= 0.0) negative.push(in.p[k], in.bary[k]);
    if ((s[k] > 0.0 && s[k1] < 0.0) || (s[k] < 0.0 && s[k1] > 0.0)) {
      const double w = s[k] / (s[k] - s[k1]);
      const Vec3 q = in.p[k] + w * (in.p[k1] - in.p[k]);
      const Vec3 qb = in.bary[k] + w * (in.bary[k1] - in.bary[k]);
      positive.push(q, qb);
      negative.push(q, qb);
    }
  }
}
}  // namespace

void PmvcPoint::split(std::uint32_t t, const FacePiece& piece, const detail::CornerFrame& f, std::size_t begin,
                      std::size_t end) {
  // Every visibility boundary inside the piece lies on one of these planes (through x and a
  // contour edge), so each cell of their arrangement is wholly visible or wholly hidden.
  constexpr int kMaxCells = 1 << kSplitArcs;
  Cell buffers[2][2 * kMaxCells];  // a split writes two cells per input cell before dropping empties
  Cell* cells = buffers[0];
  Cell* next = buffers[1];
  int count = 1;
  for (int k = 0; k < 3; ++k) cells[0].push(piece.p[k], piece.bary[k]);
  for (std::size_t i = begin; i < end; ++i) {
    const Vec3& e = ws_.arcNormal[ws_.arcStack[i]];
    int nextCount = 0;
    for (int c = 0; c < count; ++c) {
      Cell& positive = next[nextCount];
      Cell& negative = next[nextCount + 1];
      splitCell(cells[c], x_, e, positive, negative);
      if (positive.count >= 3) ++nextCount;
      if (negative.count >= 3) {
        if (&next[nextCount] != &negative) next[nextCount] = negative;
        ++nextCount;
      }
    }
    std::swap(cells, next);
    count = nextCount;
  }
  const Vec3& n = c_.cage_.normals[t];
  const double whole = std::abs(dot(cross(piece.p[1] - piece.p[0], piece.p[2] - piece.p[0]), n));
  bool seen[kMaxCells];
  int visibleCells = 0, cellsWithArea = 0;
  for (int c = 0; c < count; ++c) {
    const Cell& cell = cells[c];
    double area = 0.0;
    Vec3 mid{};
    for (int k = 0; k < cell.count; ++k) mid = mid + cell.p[k];
    for (int k = 1; k + 1 < cell.count; ++k) area += dot(cross(cell.p[k] - cell.p[0], cell.p[k + 1] - cell.p[0]), n);
    // Slivers (a plane through a corner, rounding) carry nothing and have ill-conditioned weights.
    seen[c] = false;
    if (std::abs(area) <= 1e-12 * whole) continue;
    ++cellsWithArea;
    seen[c] = visible(t, (1.0 / cell.count) * mid);
    visibleCells += seen[c];
  }
  if (visibleCells == 0) return;
  if (visibleCells == cellsWithArea) {  // all of it: one closed form
    addTriangle(t, piece.p, piece.bary, f, true);
    return;
  }
  for (int c = 0; c < count; ++c) {
    if (!seen[c]) continue;
    const Cell& cell = cells[c];
    for (int k = 1; k + 1 < cell.count; ++k) {  // a fan over the convex cell
      const Vec3 q[3] = {cell.p[0], cell.p[k], cell.p[k + 1]};
      const Vec3 qb[3] = {cell.bary[0], cell.bary[k], cell.bary[k + 1]};
      if (std::abs(dot(cross(q[1] - q[0], q[2] - q[0]), n)) <= 1e-12 * whole) continue;
      addTriangle(t, q, qb, detail::cornerFrame(x_, q), true);
    }
  }
}

namespace {
// The quick rejections of collectFaceArcs for all `arcs` contour arcs, branch-free over the
// arcs' coordinates so that it vectorises; mask[i] = (outside the cap) + 2 (outside a plane of
// the cone). Returns how many arcs the cap keeps.
// Compiled also for AVX2 and AVX-512 (picked at run time); none of them contracts to fused
// multiply-adds, so every version gives the same bits.
__attribute__((target_clones("avx512f", "avx2", "default"), noinline)) std::size_t rejectArcs(std::size_t arcs, const PositiveMeanValueCoordinates::Workspace& ws, const Vec3& c, double capCos,
                       double capSin, double side, const Vec3 edge[3], double* __restrict mask) {
  const double *__restrict X = ws.arcX.data(), *__restrict Y = ws.arcY.data(), *__restrict Z = ws.arcZ.data();
  const double *__restrict C = ws.arcCos.data(), *__restrict S = ws.arcSin.data();
  const double *__restrict AX = ws.fromX.data(), *__restrict AY = ws.fromY.data(), *__restrict AZ = ws.fromZ.data();
  const double *__restrict BX = ws.alongX.data(), *__restrict BY = ws.alongY.data(), *__restrict BZ = ws.alongZ.data();
  const Vec3 e0 = edge[0], e1 = edge[1], e2 = edge[2];
  for (std::size_t i = 0; i < arcs; ++i) {
    const double cosSum = capCos * C[i] - capSin * S[i];
    const double sinSum = capSin * C[i] + capCos * S[i];
    const bool apart = (sinSum > 0.0) & (c.x * X[i] + c.y * Y[i] + c.z * Z[i] < cosSum - 1e-12);
    // g0 + s g1 >= 0 on the cone's side of plane k (as in cuts()).
    const double g00 = side * (e0.x * AX[i] + e0.y * AY[i] + e0.z * AZ[i]);
    const double g01 = side * (e0.x * BX[i] + e0.y * BY[i] + e0.z * BZ[i]);
    const double g10 = side * (e1.x * AX[i] + e1.y * AY[i] + e1.z * AZ[i]);
    const double g11 = side * (e1.x * BX[i] + e1.y * BY[i] + e1.z * BZ[i]);
    const double g20 = side * (e2.x * AX[i] + e2.y * AY[i] + e2.z * AZ[i]);
    const double g21 = side * (e2.x * BX[i] + e2.y * BY[i] + e2.z * BZ[i]);
    const bool out = ((g00 < 0.0) & (g00 + g01 < 0.0)) | ((g10 < 0.0) & (g10 + g11 < 0.0)) | ((g20 < 0.0) & (g20 + g21 < 0.0));
    mask[i] = (apart ? 1.0 : 0.0) + (out ? 2.0 : 0.0);
  }
  std::size_t inCap = 0;  // apart: mask 1 or 3
  for (std::size_t i = 0; i < arcs; ++i) inCap += std::size_t(mask[i] == 0.0 || mask[i] == 2.0);
  return inCap;
}
}  // namespace

void PmvcPoint::collectFaceArcs(std::uint32_t t, const detail::CornerFrame& f, const FacePiece& face) {
  // Two quick rejections first, in one branch-free loop over the arcs' coordinates (it
  // vectorises); the exact tests (behind, cuts) run on what is left.
  // - A cap around the face (centre c, through its farthest corner), usable while it is smaller
  //   than a hemisphere: caps are disjoint when angle(c, c_arc) > r + r_arc, i.e. (r + r_arc < pi)
  //   cos angle < cos(r + r_arc). Should it reject every arc, it is not used (as if unusable).
  // - Both ends of the edge outside one of the cone's planes: cuts() would find an empty interval
  //   for that plane (g0 < 0 and g0 + g1 < 0 give s = -g0 / g1 outside [0, 1] exactly), so this
  //   drops only arcs cuts() drops.
  (void)face;
  const std::size_t arcs = ws_.contour.size();
  const Vec3 m = f.u[0] + f.u[1] + f.u[2];
  const double length = norm(m);
  bool useCap = false;
  Vec3 c{};
  double capCos = 0.0, capSin = 0.0;
  if (length > 0.0) {
    c = (1.0 / length) * m;
    capCos = std::min({dot(c, f.u[0]), dot(c, f.u[1]), dot(c, f.u[2])});
    capSin = std::sqrt(std::max(0.0, 1.0 - capCos * capCos));
    useCap = capCos > 0.0;
  }
  const std::size_t inCap = rejectArcs(arcs, ws_, c, capCos, capSin, side_, f.edgeCross, ws_.arcMask.data());
  const double* mask = ws_.arcMask.data();  // 1: outside the cap, 2: outside a plane, 3: both
  const double reject = useCap && inCap > 0 ? 0.5 : 1.5;  // mask > reject: rejected
  for (std::uint32_t arc = 0; arc < arcs; ++arc) {
    if (mask[arc] > reject) continue;
    if (behind(t, arc) || !cuts(t, arc, f)) continue;
    ws_.arcStack.push_back(arc);
    ws_.arcKind.push_back(kCrosses);
  }
}

void PmvcPoint::refine(std::uint32_t t, const FacePiece& piece, int depth, std::size_t arcsBegin, std::size_t arcsEnd) {
  const detail::CornerFrame f = detail::cornerFrame(x_, piece.p);
  if (allVisible_) {
    addTriangle(t, piece.p, piece.bary, f, true);
    return;
  }
  // The arcs that can cut this piece, pushed above the parent's.
  const std::size_t begin = ws_.arcStack.size();
  if (depth == 0) {
    collectFaceArcs(t, f, piece);
  } else {
    for (std::size_t i = arcsBegin; i < arcsEnd; ++i) {
      const std::uint32_t arc = ws_.arcStack[i];
      if (!cuts(t, arc, f)) continue;
      ws_.arcStack.push_back(arc);
      ws_.arcKind.push_back(kCrosses);
    }
  }
  const std::size_t end = ws_.arcStack.size();
  if (end == begin) {
    addTriangle(t, piece.p, piece.bary, f, visible(t, centroid(piece.p)));
  } else if (end - begin <= std::size_t(kSplitArcs)) {
    split(t, piece, f, begin, end);
  } else if (depth >= kMaxDepth || std::abs(detail::solidAngle(f.u[0], f.u[1], f.u[2])) <= c_.leafSolidAngle_) {
    // A leaf: whole or nothing by its centroid; the whole piece bounds the error.
    ++leaves_;
    ambiguous_ += addTriangle(t, piece.p, piece.bary, f, visible(t, centroid(piece.p)));
  } else {
    // Four children by the edge midpoints, all oriented as the parent.
    const Vec3 mp[3] = {0.5 * (piece.p[0] + piece.p[1]), 0.5 * (piece.p[1] + piece.p[2]), 0.5 * (piece.p[2] + piece.p[0])};
    const Vec3 mb[3] = {0.5 * (piece.bary[0] + piece.bary[1]), 0.5 * (piece.bary[1] + piece.bary[2]),
                        0.5 * (piece.bary[2] + piece.bary[0])};
    constexpr std::uint32_t none = FacePiece::kNotVertex;
    const FacePiece children[4] = {
        {{piece.p[0], mp[0], mp[2]}, {piece.bary[0], mb[0], mb[2]}, {piece.vertex[0], none, none}},
        {{mp[0], piece.p[1], mp[1]}, {mb[0], piece.bary[1], mb[1]}, {none, piece.vertex[1], none}},
        {{mp[2], mp[1], piece.p[2]}, {mb[2], mb[1], piece.bary[2]}, {none, none, piece.vertex[2]}},
        {{mp[0], mp[1], mp[2]}, {mb[0], mb[1], mb[2]}, {none, none, none}}};
    for (const FacePiece& child : children) refine(t, child, depth + 1, begin, end);
  }
  ws_.arcStack.resize(begin);
  ws_.arcKind.resize(begin);
}

void PmvcPoint::addFace(std::uint32_t t) {
  const Triangle& tri = c_.cage_.triangles[t];
  const FacePiece face{{c_.cage_.vertices[tri[0]], c_.cage_.vertices[tri[1]], c_.cage_.vertices[tri[2]]},
                       {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}},
                       {tri[0], tri[1], tri[2]}};
  refine(t, face, 0, 0, ws_.contour.size());
}

}  // namespace cagebake
