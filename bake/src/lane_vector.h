// A block's lanes of one unknown as a single GCC/Clang vector (the vector_size extension).
//
// Why: the solver's loops over a compile-time lane count (4, 8, 16) are fully unrolled by the
// compiler before its vectoriser runs, and the unrolled accumulations were left as scalar code
// (one movss/addss per lane; docs/harmonic.md "Performance"). A vector type makes each line one
// SIMD operation per register (16 floats: four SSE2 or two AVX registers) whatever the target.
// The operations are element-wise IEEE operations in the same order as the scalar loops, so the
// results are bitwise the same.
#pragma once

#include <cstring>

namespace cagebake::detail {

template <class T, int L>
struct LaneVectorOf {
  typedef T type __attribute__((vector_size(L * sizeof(T))));
};
template <class T>
struct LaneVectorOf<T, 1> {
  typedef T type;
};
// L lanes of T (L a power of two); a plain T for one lane.
template <class T, int L>
using LaneVector = typename LaneVectorOf<T, L>::type;

// Unaligned load and store (a memcpy of a fixed size compiles to vector moves). Out-parameters,
// not return values: a vector returned by value from an inline function draws GCC's -Wpsabi note
// about the AVX calling convention even where it is inlined.
template <class V, class T>
inline void loadLanes(V& v, const T* p) {
  std::memcpy(&v, p, sizeof(V));
}
template <class V, class T>
inline void storeLanes(T* p, const V& v) {
  std::memcpy(p, &v, sizeof(V));
}

}  // namespace cagebake::detail
