// One multigrid V-cycle over a MultigridHierarchy as the preconditioner of lane_pcg.h
// (mgpcg.h "Preconditioner"): per level, the smoother policy's pre-smoothing from x = 0, the
// residual, its restriction, the V-cycle of the next coarser level (the coarsest: the exact
// dense solve), the prolonged correction and the policy's post-smoothing.
#pragma once

#include "coarsest_solve.h"
#include "multigrid_hierarchy.h"
#include "multigrid_smoother.h"
#include "parallel_buffer.h"

#include <cstddef>
#include <vector>

namespace cagebake::harmonic::multigrid {

// The V-cycle's per-level vectors for one lane width.
struct VcycleBuffers {
  struct Level {
    detail::Buffer<VReal> b, x0, x1, res, tmp;  // level 0: b is the CG residual, rounded
    VReal* x = nullptr;  // the buffer holding the V-cycle result
  };
  std::vector<Level> level;
  std::vector<double> coarse;  // the coarsest solve's right-hand side and solution, in double

  // Zeroed buffers for `lanes` lanes; jacobi: the smoother is not in place (x1 and tmp).
  VcycleBuffers(const MultigridHierarchy& h, std::size_t lanes, bool jacobi);
  // Bytes the constructor allocates.
  static std::size_t bytes(const MultigridHierarchy& h, std::size_t lanes, bool jacobi);
};

// The V-cycle at lane width L with smoother policy Smoother (multigrid_smoother.h), as a
// preconditioner: input() is where the residual goes (in VReal), apply() returns M^-1 input.
template <int L, class Smoother>
class Vcycle {
 public:
  using Real = VReal;
  Vcycle(const MultigridHierarchy& h, const CoarsestCholesky& coarsest, const Smoother& smoother, VcycleBuffers& buffers)
      : h_(h), coarsest_(coarsest), smoother_(smoother), buf_(buffers) {}

  VReal* input() const { return buf_.level[0].b.data(); }
  const VReal* apply() const {
    run(0, input());
    return buf_.level[0].x;
  }

  // The V-cycle from level li down, right-hand side b; the result is in buf_.level[li].x.
  void run(int li, const VReal* b) const {
    const MultigridLevel& lv = h_.level(li);
    auto& lb = buf_.level[std::size_t(li)];
    if (li + 1 == h_.size()) {  // exact dense solve: L L^T x = b
      coarsest_.solve(b, L, buf_.coarse.data(), lb.x0.data());
      lb.x = lb.x0.data();
      return;
    }
    SmootherState st{lb.x0.data(), lb.x1.data(), lb.tmp.data()};
    smoother_.template pre<L>(lv, b, st);
    residual<L>(lv, static_cast<const VReal*>(st.x), b, lb.res.data());
    auto& cb = buf_.level[std::size_t(li) + 1];
    restrictResidual<L>(h_.level(li + 1), lb.res.data(), cb.b.data());
    run(li + 1, cb.b.data());
    prolongAdd<L>(lv, cb.x, st.x);
    smoother_.template post<L>(lv, b, st);
    lb.x = st.x;
  }

 private:
  const MultigridHierarchy& h_;
  const CoarsestCholesky& coarsest_;
  const Smoother& smoother_;
  VcycleBuffers& buf_;
};

}  // namespace cagebake::harmonic::multigrid
