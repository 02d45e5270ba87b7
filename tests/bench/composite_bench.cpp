// Composite MGPCG benchmark (docs/harmonic.md "Composite solver"): built by default, not
// registered with ctest, not run by CI. On the 3D Poisson problem with Dirichlet data on the
// faces of an n^3 box (n = 63, 127), the same matrix and right-hand sides solved in one run by
//  - the composite MGPCG over CSR (bake/src/composite_mgpcg.h) with the trilinear hierarchy of
//    tests/unit/composite_poisson.h, for each smoother and sweep count,
//  - today's uniform Mgpcg (cagebake/bake/mgpcg.h) on the LaplaceSystem of the same box,
//  - Eigen's ConjugateGradient with the diagonal preconditioner (one lane; its own stopping
//    norm ||r||_2 <= tol ||b||_2, which is looser than our infinity-norm rule for this data).
// Prints iterations (max over lanes), setup and solve seconds (solve: the rest of the job's wall
// time, its workspace allocation included) and unknowns x lanes / s. Repeats run round-robin.
// Every smoother variant runs up to 63^3; above that only the default, once (a minute in all).
// Run: build/bin/cagebake_bench_composite [--sizes 63,127] [--lanes 8] [--repeat 3] [--no-eigen]
#include "composite_mgpcg.h"
#include "composite_poisson.h"

#include "bench_main.h"
#include "cagebake/bake/laplace_system.h"
#include "cagebake/bake/mgpcg.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace {

using namespace cagebake::harmonic;
using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The box's LaplaceSystem: (n + 2)^3 samples, the outer layer Dirichlet with value row = its
// sample index, unknowns inside (the same 7-point matrix as composite_poisson.h's, same order).
LaplaceSystem boxSystem(int n, std::vector<std::int64_t>& dirichletSamples) {
  LaplaceSystemInput in;
  in.nx = in.ny = in.nz = n + 2;
  const std::int64_t total = std::int64_t(n + 2) * (n + 2) * (n + 2);
  in.classes.assign(std::size_t(total), SampleClass::Unknown);
  for (int z = 0; z < n + 2; ++z)
    for (int y = 0; y < n + 2; ++y)
      for (int x = 0; x < n + 2; ++x) {
        if (x > 0 && y > 0 && z > 0 && x <= n && y <= n && z <= n) continue;
        const std::int64_t s = x + std::int64_t(n + 2) * (y + std::int64_t(n + 2) * z);
        in.classes[std::size_t(s)] = SampleClass::Dirichlet;
        in.dirichlet.push_back({s, std::int32_t(dirichletSamples.size())});
        dirichletSamples.push_back(s);
      }
  return buildLaplaceSystem(in);
}

// Boundary data for `lanes` columns: lane l is a rough function of the sample's coordinates
// (a different pattern per lane), like a block of hat functions' mixture.
BoundaryValues boundaryData(int n, const std::vector<std::int64_t>& samples, int lanes) {
  const std::int64_t m = n + 2;
  std::vector<double> dense(samples.size() * std::size_t(lanes));
  for (std::size_t r = 0; r < samples.size(); ++r) {
    const std::int64_t s = samples[r], x = s % m, y = (s / m) % m, z = s / (m * m);
    for (int l = 0; l < lanes; ++l) dense[r * std::size_t(lanes) + std::size_t(l)] = double((x + 3 * y + 7 * z + 5 * l) % (11 + l)) / (11.0 + l);
  }
  return BoundaryValues::dense(std::int32_t(samples.size()), lanes, dense.data());
}

struct Row {
  std::string solver;
  int lanes = 0, iterations = 0;
  double setup = 1e30, solve = 1e30;  // min over repeats
  double setupMax = 0, solveMax = 0;
};

void print(int n, const Row& r) {
  const double U = double(n) * n * n;
  std::printf("| %d^3 | %-34s | %2d | %4d | %6.3f (%6.3f) | %7.3f (%7.3f) | %8.2f |\n", n, r.solver.c_str(), r.lanes, r.iterations, r.setup,
              r.setupMax, r.solve, r.solveMax, U * r.lanes / r.solve / 1e6);
}

void record(Row& r, double setup, double solve) {
  r.setup = std::min(r.setup, setup);
  r.setupMax = std::max(r.setupMax, setup);
  r.solve = std::min(r.solve, solve);
  r.solveMax = std::max(r.solveMax, solve);
}

double maxDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

int run(int argc, char** argv) {
  std::vector<int> sizes = {63, 127};
  int lanes = 8, repeat = 3;
  bool eigen = true;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--sizes" && a + 1 < argc) {
      sizes.clear();
      for (char* t = std::strtok(argv[++a], ","); t; t = std::strtok(nullptr, ",")) sizes.push_back(std::atoi(t));
    } else if (arg == "--lanes" && a + 1 < argc) {
      lanes = std::atoi(argv[++a]);
    } else if (arg == "--repeat" && a + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++a]));
    } else if (arg == "--no-eigen") {
      eigen = false;
    } else {
      std::fprintf(stderr, "usage: %s [--sizes 63,127] [--lanes 8] [--repeat 3] [--no-eigen]\n", argv[0]);
      return 64;
    }
  }
  const double tol = 1e-9;
  std::printf("Poisson on n^3 boxes, Dirichlet data on the faces, tolerance %.0e (||D^-1 r||_inf rule), %d repeats: min (max) seconds\n\n", tol,
              repeat);
  std::printf("| box | solver | lanes | iterations | setup s | solve s | M unknowns x lanes / s |\n|---|---|---|---|---|---|---|\n");
  for (int n : sizes) {
    std::vector<std::int64_t> samples;
    const LaplaceSystem sys = boxSystem(n, samples);
    const BoundaryValues values = boundaryData(n, samples, lanes);
    const std::size_t U = std::size_t(sys.unknownCount);
    std::vector<double> b(U * std::size_t(lanes));
    sys.assembleRhs(values, 0, lanes, b.data());
    std::vector<double> xUniform(b.size()), x(b.size());

    const testing::PoissonProblem pb = testing::boxPoisson(n, testing::CoarseRule::Coincident);
    if (std::size_t(pb.hierarchy.matrix.rows) != U) throw std::logic_error("bench: the two boxes differ");
    const testing::PoissonProblem pbSupport = testing::boxPoisson(n, testing::CoarseRule::Support);
    struct Variant {
      const char* name;
      CompositeSmoother smoother;
      int sweeps;
      testing::CoarseRule rule;
      double sorOmega = 1.0;
    };
    const Variant variants[] = {
        {"composite, multicolour GS x2", CompositeSmoother::MulticolourGaussSeidel, 2, testing::CoarseRule::Coincident},
        {"composite, multicolour GS x1", CompositeSmoother::MulticolourGaussSeidel, 1, testing::CoarseRule::Coincident},
        {"composite, multicolour SOR 1.3 x2", CompositeSmoother::MulticolourGaussSeidel, 2, testing::CoarseRule::Coincident, 1.3},
        {"composite, Chebyshev deg 2", CompositeSmoother::Chebyshev, 2, testing::CoarseRule::Coincident},
        {"composite, Chebyshev deg 3", CompositeSmoother::Chebyshev, 3, testing::CoarseRule::Coincident},
        {"composite, Jacobi x2", CompositeSmoother::Jacobi, 2, testing::CoarseRule::Coincident},
        {"composite, GS x2, support-rule coarse", CompositeSmoother::MulticolourGaussSeidel, 2, testing::CoarseRule::Support},
    };
    // The jobs: today's uniform MGPCG (its defaults, the same tolerance), then the composite
    // variants (every one up to 63^3; above, only the default), each at `lanes` and 1 lane.
    // Repeats run round-robin, so that every job sees the same mix of load from other processes.
    struct Job {
      Row row;
      std::function<SolveReport(std::vector<double>& x, double& setup)> run;
    };
    std::vector<Job> jobs;
    jobs.push_back({Row{"uniform Mgpcg (red-black GS)", lanes}, [&](std::vector<double>& xo, double& setup) {
                      MgpcgOptions o;
                      o.tolerance = tol;
                      const auto t0 = Clock::now();
                      const Mgpcg solver(sys, o);
                      setup = seconds(t0);
                      xo.assign(b.size(), 0.0);
                      return solver.solve(b.data(), xo.data(), lanes);
                    }});
    for (const Variant& v : variants) {
      if (n > 63 && &v != &variants[0]) continue;
      for (int L : {lanes, 1}) {
        if (L == 1 && v.sweeps != 2) continue;
        jobs.push_back({Row{v.name, L}, [&, v, L](std::vector<double>& xo, double& setup) {
                          CompositeMgpcgOptions o;
                          o.tolerance = tol;
                          o.smoother = v.smoother;
                          o.sweeps = v.sweeps;
                          o.sorOmega = v.sorOmega;
                          const CompositeMgpcg solver(v.rule == testing::CoarseRule::Support ? pbSupport.hierarchy : pb.hierarchy, o);
                          setup = solver.setupSeconds();
                          std::vector<double> bl(U * std::size_t(L));
                          for (std::size_t i = 0; i < U; ++i)
                            for (int l = 0; l < L; ++l) bl[i * L + l] = b[i * std::size_t(lanes) + l];
                          xo.assign(bl.size(), 0.0);
                          return solver.solve(bl.data(), xo.data(), L);
                        }});
      }
    }
    const int reps = n > 63 ? 1 : repeat;
    for (int k = 0; k < reps; ++k)
      for (std::size_t j = 0; j < jobs.size(); ++j) {
        std::vector<double> xo;
        double setup = 0.0;
        const auto t0 = Clock::now();
        const SolveReport rep = jobs[j].run(xo, setup);
        record(jobs[j].row, setup, seconds(t0) - setup);
        jobs[j].row.iterations = rep.iterations;
        if (!rep.allConverged() && jobs[j].row.solver.find("NOT") == std::string::npos) jobs[j].row.solver += " (NOT converged)";
        if (j == 0) xUniform = xo;
        if (j == 1) x = xo;
      }
    for (const Job& j : jobs) print(n, j.row);
    std::printf("|     | max |x_composite - x_uniform| = %.1e (both to %.0e) | | | | | |\n", maxDiff(x, xUniform), tol);

    if (eigen) {  // one lane
      Row r{"Eigen CG + diagonal preconditioner", 1};
      Eigen::VectorXd be(static_cast<Eigen::Index>(U)), xe;
      for (std::size_t i = 0; i < U; ++i) be[Eigen::Index(i)] = b[i * std::size_t(lanes)];
      std::vector<Eigen::Triplet<double>> t;
      const CsrMatrix& A = pb.hierarchy.matrix;
      for (std::int32_t i = 0; i < A.rows; ++i)
        for (std::int64_t e = A.rowStart[i]; e < A.rowStart[i + 1]; ++e) t.emplace_back(i, A.column[e], A.value[e]);
      Eigen::SparseMatrix<double, Eigen::RowMajor> M(A.rows, A.rows);
      M.setFromTriplets(t.begin(), t.end());
      for (int k = 0; k < std::min(repeat, 1); ++k) {
        auto t0 = Clock::now();
        Eigen::ConjugateGradient<Eigen::SparseMatrix<double, Eigen::RowMajor>, Eigen::Lower | Eigen::Upper> cg;
        cg.setTolerance(tol);
        cg.setMaxIterations(5000);
        cg.compute(M);
        const double setup = seconds(t0);
        t0 = Clock::now();
        xe = cg.solve(be);
        record(r, setup, seconds(t0));
        r.iterations = int(cg.iterations());
      }
      print(n, r);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cagebake::bench::guardedMain("cagebake_bench_composite", run, argc, argv); }
