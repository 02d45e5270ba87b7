// The planner behind planValuedSamples (exterior_band.h): which samples a bake stores, and a
// recipe for every exterior band sample, one member function per pass in the order the header
// comment of exterior_band.h lists them. The counters the passes keep live in ValuedSamples'
// BandCounts; the compaction that drops unresolved samples renumbers the arrays in place and
// leaves them alone.
#pragma once

#include "cagebake/bake/exterior_band.h"

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace cagebake::harmonic {

class BandPlanner {
 public:
  // See planValuedSamples; the arguments must outlive the planner.
  BandPlanner(const LaplaceSystem& system, const std::vector<Cut>& cuts, const std::vector<WallCut>* walls);

  // The valued samples within `width` of the interior (plus alsoValued), with their recipes.
  // Throws std::invalid_argument when alsoValued is not one byte per sample.
  ValuedSamples plan(int width, const std::vector<std::uint8_t>* alsoValued);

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

  bool interior(std::int64_t s) const { return sys_.classes[std::size_t(s)] != SampleClass::Outside; }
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

  const LaplaceSystem& sys_;
  const std::vector<Cut>& cuts_;
  const std::vector<WallCut>* walls_;
  std::int64_t dims_[3];
  std::int64_t total_;

  ValuedSamples v_;
  std::vector<std::int32_t> valuedOf_;  // per sample: its valued index, -1 if none
  std::vector<std::uint8_t> pass_;      // per valued sample: the pass that valued it (0: interior)
  std::vector<Pending> pending_;        // pass 1's ghost terms, by band sample
  // pending_ groups whose thetas sum below kMinGhostWeight, for the thin-ghost pass.
  std::vector<std::pair<std::size_t, std::size_t>> lightGhosts_;
  std::int64_t remaining_ = 0;  // valued samples without a value yet
};

}  // namespace cagebake::harmonic
