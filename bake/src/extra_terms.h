// Right-hand-side terms of rows appended after a system's own boundary rows (the re-entrant
// patches' ring and inner rows: reentrant_patch.cpp, adaptive_patch.cpp).
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cstdint>
#include <vector>

namespace cagebake::detail {

// b[i] += weight x extra[row - base] for every right-hand-side term of `system` whose row is
// >= base. System: any system with unknownCount and the CSR term arrays termStart, termRow,
// termWeight (harmonic::LaplaceSystem, harmonic::CompositeSystem). b and extra are lane-major
// (lanes values per unknown / per row). Each unknown's sum runs in term order, so the result
// does not depend on the thread count.
template <class System>
void addExtraTerms(const System& system, std::int32_t base, const std::vector<double>& extra, int lanes, double* b) {
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, system.unknownCount, 4096), [&](const tbb::blocked_range<std::int32_t>& r) {
    for (std::int32_t i = r.begin(); i != r.end(); ++i)
      for (std::int64_t t = system.termStart[std::size_t(i)]; t < system.termStart[std::size_t(i) + 1]; ++t) {
        const std::int32_t row = system.termRow[std::size_t(t)];
        if (row < base) continue;
        const double w = system.termWeight[std::size_t(t)];
        const double* e = extra.data() + std::size_t(row - base) * std::size_t(lanes);
        double* o = b + std::size_t(i) * std::size_t(lanes);
        for (int l = 0; l < lanes; ++l) o[l] += w * e[l];
      }
  });
}

}  // namespace cagebake::detail
