// The planner behind planValuedSamples (exterior_band.h): which samples a bake stores, and a
// recipe for every exterior band sample, one member function per pass in the order the header
// comment of exterior_band.h lists them. The counters the passes keep live in ValuedSamples'
// BandCounts; the compaction that drops unresolved samples renumbers the arrays in place and
// leaves them alone.
#pragma once

#include "cagebake/bake/exterior_band.h"
#include "sample_blocks.h"

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace cagebake::harmonic {

class BandPlanner {
 public:
  // See planValuedSamples; the arguments must outlive the planner.
  BandPlanner(const LaplaceSystem& system, const std::vector<Cut>& cuts, const std::vector<WallCut>* walls);
  // Sparse (planValuedSamplesSparse): the voxeliser's block classes and the tiny-theta rule's
  // Dirichlet samples (sorted by sample; CompositeSystem::dirichlet).
  BandPlanner(const BlockClasses& classes, const std::vector<DirichletSample>& dirichlet, const std::vector<Cut>& cuts,
              const std::vector<WallCut>* walls);

  // The valued samples within `width` of the interior (plus alsoValued), with their recipes.
  // Throws std::invalid_argument when alsoValued is not one byte per sample.
  ValuedSamples plan(int width, const std::vector<std::uint8_t>* alsoValued);
  // The same from block classes; alsoValued: flat sample indices.
  ValuedSamples planSparse(int width, const std::vector<std::int64_t>& alsoValued);

 private:
  using Recipe = ValuedSamples::Recipe;
  using RecipeKind = ValuedSamples::RecipeKind;
  using GhostTerm = ValuedSamples::GhostTerm;
  // A ghost term waiting for its band sample (pass 1).
  struct Pending {
    std::int32_t band;
    GhostTerm term;
  };
  static constexpr std::uint8_t kUnset = 255;  // pass_ of a sample without a value yet

  // The passes, in order.
  std::vector<std::uint8_t> bandMask(int width, const std::vector<std::uint8_t>* alsoValued) const;
  void indexSamples(const std::vector<std::uint8_t>& mask);
  void indexSamplesSparse(int width, const std::vector<std::int64_t>& alsoValued);
  ValuedSamples planPasses();  // classifyInterior .. linkRecipes
  void classifyInterior();
  void ghostPass();
  void wallPass(bool oppositeOnly);
  void linePasses();
  void reachPass();
  void thinGhostPass();
  void planePasses();
  void meanPasses();
  void dropUnresolved();
  void linkRecipes();

  // One pass over the samples still without a value: termsFor(s, c, termBegin) appends terms of
  // `kind` for sample s at coordinates c; a sample that got any becomes a recipe, valued in pass
  // `value` (so later samples of the same pass do not read it). Returns how many.
  template <class TermsFor>
  std::int64_t valuePass(RecipeKind kind, std::uint8_t value, TermsFor&& termsFor);
  // The recipe of pending_[p, q) (one band sample's ghost terms), valued in pass `value`.
  void addGhost(std::size_t p, std::size_t q, std::uint8_t value);
  std::int32_t termCount(RecipeKind kind) const;

  bool interior(std::int64_t s) const { return classes_.of(s) != SampleClass::Outside; }
  // Valued index of sample s (in the grid), -1 if none.
  std::int32_t valuedOf(std::int64_t s) const {
    if (!blocks_) return valuedOf_[std::size_t(s)];
    constexpr int B = kClassBlockSide;
    const std::int64_t i = s % dims_[0], j = (s / dims_[0]) % dims_[1], k = s / (dims_[0] * dims_[1]);
    const std::int32_t t = blocks_->table[std::size_t(blocks_->blockIndex(i / B, j / B, k / B))];
    return t < 0 ? -1 : blockValued_[std::size_t(t) * kClassBlockVolume + std::size_t(i % B + B * (j % B + B * (k % B)))];
  }
  void coordinatesOf(std::int64_t s, std::int64_t c[3]) const {
    c[0] = s % dims_[0];
    c[1] = (s / dims_[0]) % dims_[1];
    c[2] = s / (dims_[0] * dims_[1]);
  }
  // Whether c + k d is still in the grid.
  bool inGrid(const std::int64_t c[3], std::int64_t k, int dx, int dy, int dz) const {
    const std::int64_t x = c[0] + k * dx, y = c[1] + k * dy, z = c[2] + k * dz;
    return x >= 0 && y >= 0 && z >= 0 && x < dims_[0] && y < dims_[1] && z < dims_[2];
  }
  std::int64_t stepOf(int dx, int dy, int dz) const { return dx + dims_[0] * (dy + dims_[1] * dz); }
  // Whether valued index k (-1: not valued) got its value before pass `before`.
  bool valuedBefore(std::int32_t k, std::uint8_t before) const { return k >= 0 && pass_[std::size_t(k)] < before; }

  ClassLookup classes_;
  const std::vector<DirichletSample>& dirichlet_;
  const std::vector<std::int32_t>* unknownOfSample_ = nullptr;  // dense only
  const std::vector<Cut>& cuts_;
  const std::vector<WallCut>* walls_;
  std::int64_t dims_[3];
  std::int64_t total_;
  const BlockClasses* blocks_ = nullptr;  // sparse: valuedOf reads blockValued_ (512 per surface block)
  std::vector<std::int32_t> blockValued_;

  ValuedSamples v_;
  std::vector<std::int32_t> valuedOf_;  // per sample: its valued index, -1 if none
  std::vector<std::uint8_t> pass_;      // per valued sample: the pass that valued it (0: interior)
  std::vector<Pending> pending_;        // pass 1's ghost terms, by band sample
  // pending_ groups whose thetas sum below kMinGhostWeight, for the thin-ghost pass.
  std::vector<std::pair<std::size_t, std::size_t>> lightGhosts_;
  std::int64_t remaining_ = 0;  // valued samples without a value yet
};

// planValuedSamples on the sparse voxeliser's classes (sparse_voxelizer.h): the same band samples
// and recipes, but of the interior only the samples within 2 (Chebyshev) of an exterior sample are
// valued (every interior sample a recipe reads; planValuedSamples values them all), so its memory
// grows with the surface. Unknown samples' source is -1 (there is no uniform unknown numbering).
// Restricted to the samples a recipe reads (as adaptive_bake.cpp's compactBand does), both
// plans are the same arrays. alsoValued: flat sample indices (any order, duplicates allowed).
// Throws std::invalid_argument for an alsoValued sample outside the grid and std::logic_error
// when a valued sample lies outside the surface blocks (a voxelisation reach below max(width, 2)).
ValuedSamples planValuedSamplesSparse(const BlockClasses& classes, const std::vector<DirichletSample>& dirichlet,
                                      const std::vector<Cut>& cuts, int width, const std::vector<std::int64_t>& alsoValued,
                                      const std::vector<WallCut>* walls);

// The plan restricted to its Band samples and the samples their recipes read (near the cage),
// renumbered, in sample order; Unknown samples' source becomes their own index (the caller fills
// x per valued sample). Keeps an adaptive bake's band buffers O(surface).
ValuedSamples compactBand(const ValuedSamples& v);

}  // namespace cagebake::harmonic
