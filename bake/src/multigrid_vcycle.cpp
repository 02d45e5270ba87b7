// The V-cycle's buffers (multigrid_vcycle.h).
#include "multigrid_vcycle.h"

namespace cagebake::harmonic::multigrid {

VcycleBuffers::VcycleBuffers(const MultigridHierarchy& h, std::size_t L, bool jacobi) {
  level.resize(std::size_t(h.size()));
  for (int l = 0; l < h.size(); ++l) {
    const std::size_t n = std::size_t(h.level(l).n);
    const bool last = l + 1 == h.size();
    auto& lb = level[std::size_t(l)];
    detail::parallelAssign(lb.b, n * L, VReal(0));
    detail::parallelAssign(lb.x0, n * L, VReal(0));
    if (!last) {
      detail::parallelAssign(lb.res, n * L, VReal(0));
      if (jacobi) {  // Gauss-Seidel works in place
        detail::parallelAssign(lb.x1, n * L, VReal(0));
        detail::parallelAssign(lb.tmp, h.level(l).boundary.size() * L, VReal(0));
      }
    } else {
      coarse.assign(n * L, 0.0);
    }
  }
}

std::size_t VcycleBuffers::bytes(const MultigridHierarchy& h, std::size_t L, bool jacobiSmoother) {
  std::size_t b = 0;
  for (int l = 0; l < h.size(); ++l) {
    const std::size_t n = std::size_t(h.level(l).n);
    const bool last = l + 1 == h.size();
    // b x0 [res], and for Jacobi (not in place) [x1 and the boundary sweeps' tmp]
    const bool jacobi = jacobiSmoother && !last;
    const std::size_t vectors = last ? 2 : jacobi ? 4 : 3;
    b += (vectors * n * L + (jacobi ? h.level(l).boundary.size() * L : 0)) * sizeof(VReal);
    if (last) b += n * L * 8;  // the coarsest solve in double
  }
  return b;
}

}  // namespace cagebake::harmonic::multigrid
