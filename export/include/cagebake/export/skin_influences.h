// Skin influences for glTF (and any engine's linear blend skinning): at most K joints and
// weights per vertex in sets of 4, quantised by the glTF 2.0 rules.
//
// Per model point p the input row (already limited to K entries: influence_limit.h) becomes
// `sets` = ceil(K' / 4) groups of 4 slots, K' = min(K, longest row): the influences sorted by
// decreasing weight (ties: the smaller joint), so a client that reads only JOINTS_0/WEIGHTS_0
// gets the largest four; unused slots hold joint 0 with weight 0. Weights:
//   Float   - float(w), the largest then corrected so that the float weights sum to 1 in double
//             arithmetic to within one float ulp of the largest;
//   Unorm8  - integers q in 0..255 with sum q = 255 exactly (largest remainder: floor(w 255),
//             then +1 to the largest fractional parts, ties the earlier slot);
//   Unorm16 - the same with 65535.
// A slot whose quantised weight is 0 names joint 0 (glTF: no joint twice with non-zero weight,
// and the validator warns on a zero weight naming another joint).
// Throws Error(DataError, name) for an empty row, a row summing to 0, a negative or non-finite
// weight (glTF forbids them; the caller refuses or clamps them first) or a joint index beyond
// 65535; Error(Usage) for K outside 1..256, Error(Internal) for a row longer than K.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/weights.h"

namespace cagebake {

enum class SkinWeightFormat { Float, Unorm8, Unorm16 };

const char* skinWeightFormatName(SkinWeightFormat f);  // "float", "unorm8", "unorm16"

struct SkinInfluences {
  SkinWeightFormat format = SkinWeightFormat::Float;
  std::size_t points = 0;
  int sets = 0;                         // JOINTS_0 .. JOINTS_{sets-1}
  std::vector<std::uint16_t> joints;    // points x sets x 4 (point-major: slot s of point p at (p * sets * 4 + s))
  std::vector<float> weightsFloat;      // Float: as joints
  std::vector<std::uint16_t> weightsUnorm;  // Unorm8 / Unorm16: as joints (Unorm8 values 0..255)

  // The weight of slot i (dequantised: q / 255 or q / 65535 for the unorm formats).
  double weight(std::size_t i) const;
  // The influences as rows (columns increasing, zero slots dropped): what a player skins with.
  SparseRows rows() const;
};

// rows: #P rows over the cage vertices, each with at most K entries. name: for messages.
SkinInfluences makeSkinInfluences(const SparseRows& rows, int K, SkinWeightFormat format, const std::string& name);

}  // namespace cagebake
