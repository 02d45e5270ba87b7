// cagebake_prism_fem CAGE POINTS.xyz [--h H] [--grade MU] [--radius R] > weights.json
//
// An independent reference for the harmonic coordinates of an axis-aligned *prism* cage (an
// L, U, T ... profile in x-y extruded along z; every face axis-aligned): trilinear (Q1) finite
// elements with exact integration on a tensor-product mesh that fits every face exactly (no cut
// cells) and is graded toward the profile's re-entrant corners (spacing ~ h (d / R)^(1 - MU) at
// distance d < R from a re-entrant x or y coordinate), Dirichlet data = each vertex's hat
// function (the barycentric coordinates of the cage triangle holding a boundary node). Nothing is
// shared with the bake's discretisation (voxel lattice, cut cells, vertex quadrature, composite
// levels, solver): the interior operator A = K2 (x) Mz + M2 (x) Kz is diagonalised along z (a
// generalised eigenproblem of the 1D matrices) and every z mode is a 2D SPD problem solved by
// Eigen's sparse Cholesky. Values at the points are tricubic Lagrange interpolation of the nodal
// solution (the points must be a few cells from the cage: the 4x4x4 stencil must be in the mesh).
// The error of the reference itself is stated by running it at h and h/2 (tests/bench/
// adaptive_accuracy.py does): Q1 nodal error is O(h^2) on such a graded mesh.
//
// Output (stdout): JSON {"cage", "h", "grade", "radius", "mesh": [nx, ny, nz], "unknowns",
// "seconds", "w": [[per vertex] per point]}. Exit 0; 64 usage; 65 a cage that is not an
// axis-aligned prism or a point whose stencil leaves the mesh; the cage reader's codes.
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "bench_main.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/triangle_geometry.h"

namespace {

using cagebake::Cage;
using cagebake::Vec3;
using SpMat = Eigen::SparseMatrix<double>;

[[noreturn]] void fail(const std::string& file, const std::string& what) {
  throw cagebake::Error(cagebake::ExitCode::DataError, file, what);
}

// Sorted unique values, merging those within tol.
std::vector<double> uniqueSorted(std::vector<double> v, double tol) {
  std::sort(v.begin(), v.end());
  std::vector<double> out;
  for (double x : v)
    if (out.empty() || x - out.back() > tol) out.push_back(x);
  return out;
}

// Mesh nodes along one axis: every breakpoint exactly, spacing h (d/R)^(1-mu) within R of a
// re-entrant coordinate (d the distance to it), h elsewhere; nodes at equal steps of the
// cumulative integral of 1/spacing (so halving h refines the same mapping).
std::vector<double> axisNodes(const std::vector<double>& breaks, const std::vector<double>& reentrant, double h,
                              double mu, double radius) {
  const double q = 1.0 - mu;
  auto density = [&](double s) {
    double d = std::numeric_limits<double>::infinity();
    for (double c : reentrant) d = std::min(d, std::abs(s - c));
    return d >= radius ? 1.0 / h : 1.0 / (h * std::pow(std::max(d, 1e-300) / radius, q));
  };
  std::vector<double> nodes{breaks.front()};
  for (std::size_t b = 0; b + 1 < breaks.size(); ++b) {
    const double a = breaks[b], e = breaks[b + 1];
    // Cumulative integral on a fine sub-grid clustered at both ends (s = a + (e-a) (1-cos(pi t))/2),
    // which integrates the d^(-q) singularity well enough for placing nodes.
    const int m = 20000;
    std::vector<double> s(m + 1), F(m + 1, 0.0);
    for (int k = 0; k <= m; ++k) s[k] = a + (e - a) * 0.5 * (1.0 - std::cos(M_PI * double(k) / m));
    for (int k = 1; k <= m; ++k) F[k] = F[k - 1] + (s[k] - s[k - 1]) * density(0.5 * (s[k] + s[k - 1]));
    const int n = std::max(2, int(std::ceil(F[m])));
    int k = 1;
    for (int c = 1; c < n; ++c) {
      const double target = F[m] * double(c) / n;
      while (F[k] < target) ++k;
      const double t = (target - F[k - 1]) / (F[k] - F[k - 1]);
      nodes.push_back(s[k - 1] + t * (s[k] - s[k - 1]));
    }
    nodes.push_back(e);
  }
  return nodes;
}

// 1D linear-element stiffness and mass over all nodes (tridiagonal, dense storage by diagonals).
struct Matrix1D {
  std::vector<double> kd, ko, md, mo;  // diagonal and off-diagonal (i, i+1)
};
Matrix1D assemble1D(const std::vector<double>& x) {
  const std::size_t n = x.size();
  Matrix1D m{std::vector<double>(n, 0.0), std::vector<double>(n - 1, 0.0), std::vector<double>(n, 0.0),
             std::vector<double>(n - 1, 0.0)};
  for (std::size_t e = 0; e + 1 < n; ++e) {
    const double h = x[e + 1] - x[e];
    m.kd[e] += 1.0 / h, m.kd[e + 1] += 1.0 / h, m.ko[e] = -1.0 / h;
    m.md[e] += h / 3.0, m.md[e + 1] += h / 3.0, m.mo[e] = h / 6.0;
  }
  return m;
}

// Hat values of every vertex at a boundary point: the barycentric coordinates of the closest
// cage triangle (the point lies on the cage).
void hatsAt(const Cage& cage, const Vec3& p, std::vector<double>& out) {
  double best = std::numeric_limits<double>::infinity();
  std::uint32_t bt = 0;
  Vec3 bb{};
  for (std::uint32_t t = 0; t < cage.triangleCount(); ++t) {
    const auto& tri = cage.triangles[t];
    Vec3 bary;
    const Vec3 q = cagebake::closestPointOnTriangle(p, cage.vertices[tri[0]], cage.vertices[tri[1]], cage.vertices[tri[2]], bary);
    const double d = norm(q - p);
    if (d < best) best = d, bt = t, bb = bary;
  }
  std::fill(out.begin(), out.end(), 0.0);
  for (int j = 0; j < 3; ++j) out[cage.triangles[bt][j]] += bb[j];
}

// Lagrange weights of the 4 nodes around s (nodes x[i0..i0+3]).
void lagrange4(const std::vector<double>& x, double s, int& i0, double w[4]) {
  const int n = int(x.size());
  int c = int(std::upper_bound(x.begin(), x.end(), s) - x.begin()) - 1;  // x[c] <= s < x[c+1]
  i0 = std::clamp(c - 1, 0, n - 4);
  for (int a = 0; a < 4; ++a) {
    double v = 1.0;
    for (int b = 0; b < 4; ++b)
      if (b != a) v *= (s - x[i0 + b]) / (x[i0 + a] - x[i0 + b]);
    w[a] = v;
  }
}

struct Options {
  std::string cage, points;
  double h = 0.02, mu = 0.5, radius = 0.3;
};

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s CAGE POINTS.xyz [--h H] [--grade MU] [--radius R]\n"
               "  Q1 FEM reference for an axis-aligned prism cage, graded toward re-entrant corners\n"
               "  --h       mesh spacing away from re-entrant corners, world units (default 0.02)\n"
               "  --grade   mu: spacing ~ h (d/R)^(1-mu) within R of a re-entrant coordinate (default 0.5)\n"
               "  --radius  R, world units (default 0.3)\n",
               argv0);
  return 64;
}

int run(int argc, char** argv) {
  Options o;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto number = [&](double& v) {
      if (k + 1 >= argc) return false;
      char* end = nullptr;
      v = std::strtod(argv[++k], &end);
      return *end == '\0' && v > 0.0;
    };
    if (a == "--h") { if (!number(o.h)) return usage(argv[0]); }
    else if (a == "--grade") { if (!number(o.mu) || o.mu >= 1.0) return usage(argv[0]); }
    else if (a == "--radius") { if (!number(o.radius)) return usage(argv[0]); }
    else if (o.cage.empty()) o.cage = a;
    else if (o.points.empty()) o.points = a;
    else return usage(argv[0]);
  }
  if (o.points.empty()) return usage(argv[0]);
  const auto t0 = std::chrono::steady_clock::now();
  const Cage cage = cagebake::loadCage(o.cage);
  const std::size_t V = cage.vertexCount();
  const double tol = 1e-9 * cage.diagonal;

  // The prism: z levels {z0, z1}; breakpoints = the vertices' x and y.
  std::vector<double> xs, ys, zs;
  for (const Vec3& v : cage.vertices) xs.push_back(v.x), ys.push_back(v.y), zs.push_back(v.z);
  const std::vector<double> bx = uniqueSorted(xs, tol), by = uniqueSorted(ys, tol), bz = uniqueSorted(zs, tol);
  if (bz.size() != 2) fail(o.cage, "not a prism along z: its vertices have " + std::to_string(bz.size()) + " z values");
  for (std::size_t t = 0; t < cage.triangleCount(); ++t) {
    const Vec3 n = cage.normals[t];
    const int axes = (std::abs(n.x) > 1e-12) + (std::abs(n.y) > 1e-12) + (std::abs(n.z) > 1e-12);
    if (axes != 1) fail(o.cage, "triangle " + std::to_string(t) + " is not axis-aligned");
  }
  // Re-entrant corners of the profile: a breakpoint (x, y) where 3 of the 4 quadrant cells
  // around it are inside (tested at mid height with the winding number).
  const double zm = 0.5 * (bz[0] + bz[1]);
  auto insideAt = [&](double x, double y) { return cagebake::windingNumber(cage.vertices, cage.triangles, Vec3{x, y, zm}) > 0.5; };
  std::set<double> rx, ry;
  const double probe = 1e-6 * cage.diagonal;
  for (double x : bx)
    for (double y : by) {
      int in = 0;
      for (int q = 0; q < 4; ++q) in += insideAt(x + ((q & 1) ? probe : -probe), y + ((q & 2) ? probe : -probe));
      if (in == 3) rx.insert(x), ry.insert(y);
    }
  const std::vector<double> X = axisNodes(bx, {rx.begin(), rx.end()}, o.h, o.mu, o.radius);
  const std::vector<double> Y = axisNodes(by, {ry.begin(), ry.end()}, o.h, o.mu, o.radius);
  const std::vector<double> Z = axisNodes(bz, {}, o.h, o.mu, o.radius);
  const int nx = int(X.size()), ny = int(Y.size()), nz = int(Z.size());

  // 2D cells inside the profile; nodes: in the mesh (a corner of an inside cell), interior (all
  // four cells around it inside).
  std::vector<std::uint8_t> cellIn(std::size_t(nx - 1) * (ny - 1));
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) cellIn[i + std::size_t(nx - 1) * j] = insideAt(0.5 * (X[i] + X[i + 1]), 0.5 * (Y[j] + Y[j + 1]));
  auto cin = [&](int i, int j) { return i >= 0 && j >= 0 && i < nx - 1 && j < ny - 1 && cellIn[i + std::size_t(nx - 1) * j]; };
  std::vector<int> interiorIndex(std::size_t(nx) * ny, -1);
  std::vector<std::uint8_t> inMesh(std::size_t(nx) * ny, 0);
  int n2 = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int c = cin(i - 1, j - 1) + cin(i, j - 1) + cin(i - 1, j) + cin(i, j);
      inMesh[i + std::size_t(nx) * j] = c > 0;
      if (c == 4) interiorIndex[i + std::size_t(nx) * j] = n2++;
    }
  const int nzi = nz - 2;

  // 1D matrices; z restricted to interior nodes for the eigenproblem.
  const Matrix1D mx = assemble1D(X), my = assemble1D(Y), mz = assemble1D(Z);
  Eigen::MatrixXd Kz = Eigen::MatrixXd::Zero(nzi, nzi), Mz = Eigen::MatrixXd::Zero(nzi, nzi);
  for (int a = 0; a < nzi; ++a) {
    Kz(a, a) = mz.kd[a + 1], Mz(a, a) = mz.md[a + 1];
    if (a + 1 < nzi) Kz(a, a + 1) = Kz(a + 1, a) = mz.ko[a + 1], Mz(a, a + 1) = Mz(a + 1, a) = mz.mo[a + 1];
  }
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(Kz, Mz);
  const Eigen::VectorXd lambda = eig.eigenvalues();
  const Eigen::MatrixXd Phi = eig.eigenvectors();  // Phi^T Mz Phi = I, Phi^T Kz Phi = diag(lambda)

  // 2D stiffness and mass over interior nodes (element by element), and the boundary coupling
  // rows: for each interior node, its (boundary node, k2, m2) couplings.
  std::vector<Eigen::Triplet<double>> tk, tm;
  struct Couple { int i, j; double k, m; };
  std::vector<std::vector<Couple>> couple(n2);
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      if (!cin(i, j)) continue;
      const double hx = X[i + 1] - X[i], hy = Y[j + 1] - Y[j];
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
          const int ax = a & 1, ay = a >> 1, bxx = b & 1, byy = b >> 1;
          const double kx = (ax == bxx ? 1.0 : -1.0) / hx, ky = (ay == byy ? 1.0 : -1.0) / hy;
          const double mxx = hx * (ax == bxx ? 2.0 : 1.0) / 6.0, myy = hy * (ay == byy ? 2.0 : 1.0) / 6.0;
          const double k = kx * myy + mxx * ky, m = mxx * myy;
          const int ra = interiorIndex[(i + ax) + std::size_t(nx) * (j + ay)];
          const int cb = interiorIndex[(i + bxx) + std::size_t(nx) * (j + byy)];
          if (ra < 0) continue;
          if (cb >= 0) tk.emplace_back(ra, cb, k), tm.emplace_back(ra, cb, m);
          else couple[ra].push_back({i + bxx, j + byy, k, m});
        }
    }
  SpMat K2(n2, n2), M2(n2, n2);
  K2.setFromTriplets(tk.begin(), tk.end());
  M2.setFromTriplets(tm.begin(), tm.end());

  // Boundary values g_v at every boundary node of the 3D mesh, on demand (cached per 2D node).
  // Right-hand side B_v[r, a] = -(A g_v) at interior (2D r, z a+1):
  //   sum over 2D couplings (boundary 2D node, any z) + interior 2D node's own column at z = 0, nz-1.
  std::vector<Eigen::MatrixXd> B(V, Eigen::MatrixXd::Zero(n2, nzi));
  std::vector<double> hat(V);
  for (int r = 0; r < n2; ++r) {
    for (const Couple& c : couple[r]) {
      for (int zc = 0; zc < nz; ++zc) {
        hatsAt(cage, Vec3{X[c.i], Y[c.j], Z[zc]}, hat);
        for (int a = 0; a < nzi; ++a) {
          const int za = a + 1;
          double kz = 0, mzv = 0;
          if (zc == za) kz = mz.kd[za], mzv = mz.md[za];
          else if (zc == za - 1) kz = mz.ko[zc], mzv = mz.mo[zc];
          else if (zc == za + 1) kz = mz.ko[za], mzv = mz.mo[za];
          else continue;
          const double coef = c.k * mzv + c.m * kz;
          for (std::size_t v = 0; v < V; ++v) B[v](r, a) -= coef * hat[v];
        }
      }
    }
  }
  // Top and bottom faces: interior 2D nodes coupled to z = 0 (row a = 0) and z = nz-1 (a = nzi-1),
  // through K2 (x) Mz + M2 (x) Kz with the full 2D rows (interior and boundary 2D columns).
  {
    std::vector<Eigen::VectorXd> g0(V, Eigen::VectorXd::Zero(n2)), g1(V, Eigen::VectorXd::Zero(n2));
    std::vector<int> nodeI(n2), nodeJ(n2);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (interiorIndex[i + std::size_t(nx) * j] >= 0) nodeI[interiorIndex[i + std::size_t(nx) * j]] = i, nodeJ[interiorIndex[i + std::size_t(nx) * j]] = j;
    for (int r = 0; r < n2; ++r) {
      hatsAt(cage, Vec3{X[nodeI[r]], Y[nodeJ[r]], Z[0]}, hat);
      for (std::size_t v = 0; v < V; ++v) g0[v][r] = hat[v];
      hatsAt(cage, Vec3{X[nodeI[r]], Y[nodeJ[r]], Z[nz - 1]}, hat);
      for (std::size_t v = 0; v < V; ++v) g1[v][r] = hat[v];
    }
    for (std::size_t v = 0; v < V; ++v) {
      // z couplings: interior row a = 0 couples to z node 0 with (ko[0], mo[0]); a = nzi-1 to nz-1 with (ko[nz-2], mo[nz-2]).
      B[v].col(0) -= (K2 * g0[v]) * mz.mo[0] + (M2 * g0[v]) * mz.ko[0];
      B[v].col(nzi - 1) -= (K2 * g1[v]) * mz.mo[nz - 2] + (M2 * g1[v]) * mz.ko[nz - 2];
    }
  }
  // z modes: (K2 + lambda_k M2) W_k = (B Phi)_k, U = W Phi^T.
  for (std::size_t v = 0; v < V; ++v) B[v] = B[v] * Phi;
  std::vector<Eigen::MatrixXd>& W = B;  // mode k's column is replaced by its solution
  Eigen::SimplicialLDLT<SpMat> ldlt;
  SpMat S = K2 + M2;
  ldlt.analyzePattern(S);
  Eigen::MatrixXd rhs(n2, V);
  for (int k = 0; k < nzi; ++k) {
    S = K2 + lambda[k] * M2;
    ldlt.factorize(S);
    if (ldlt.info() != Eigen::Success) fail(o.cage, "mode factorisation failed");
    for (std::size_t v = 0; v < V; ++v) rhs.col(v) = B[v].col(k);
    const Eigen::MatrixXd sol = ldlt.solve(rhs);
    for (std::size_t v = 0; v < V; ++v) W[v].col(k) = sol.col(v);
  }

  // Nodal value at (i, j, zc): boundary -> hats, interior -> (W Phi^T).
  auto nodal = [&](int i, int j, int zc, std::vector<double>& out) {
    const int r = interiorIndex[i + std::size_t(nx) * j];
    if (r < 0 || zc == 0 || zc == nz - 1) {
      if (!inMesh[i + std::size_t(nx) * j]) fail(o.points, "a point's interpolation stencil leaves the mesh (too close to the cage)");
      hatsAt(cage, Vec3{X[i], Y[j], Z[zc]}, out);
      return;
    }
    for (std::size_t v = 0; v < V; ++v) out[v] = W[v].row(r).dot(Phi.row(zc - 1));
  };
  std::ifstream in(o.points);
  if (!in) throw cagebake::Error(cagebake::ExitCode::NoInput, o.points, "cannot open");
  nlohmann::json w = nlohmann::json::array();
  double px, py, pz;
  std::vector<double> val(V), acc(V);
  while (in >> px >> py >> pz) {
    int i0, j0, k0;
    double wx[4], wy[4], wz[4];
    lagrange4(X, px, i0, wx), lagrange4(Y, py, j0, wy), lagrange4(Z, pz, k0, wz);
    std::fill(acc.begin(), acc.end(), 0.0);
    for (int c = 0; c < 4; ++c)
      for (int b = 0; b < 4; ++b)
        for (int a = 0; a < 4; ++a) {
          nodal(i0 + a, j0 + b, k0 + c, val);
          const double f = wx[a] * wy[b] * wz[c];
          for (std::size_t v = 0; v < V; ++v) acc[v] += f * val[v];
        }
    w.push_back(acc);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json out = {{"cage", o.cage}, {"h", o.h}, {"grade", o.mu}, {"radius", o.radius},
                        {"mesh", {nx, ny, nz}}, {"unknowns", std::int64_t(n2) * nzi}, {"seconds", seconds}, {"w", w}};
  std::printf("%s\n", out.dump().c_str());
  std::fprintf(stderr, "cagebake_prism_fem: mesh %d x %d x %d, %lld unknowns (%d 2D x %d z modes), %zu points, %.1f s\n",
               nx, ny, nz, (long long)(std::int64_t(n2) * nzi), n2, nzi, w.size(), seconds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cagebake::bench::guardedMain("cagebake_prism_fem", run, argc, argv); }
