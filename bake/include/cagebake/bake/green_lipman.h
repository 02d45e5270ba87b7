// Green coordinates evaluated with Lipman's own per-triangle formulas (the survey's 3D
// loop with the corrected GCTriInt of methods.md section 3).
//
// This is the reference form: GreenCoordinates (green.h) evaluates the same integrals with
// the edge-potential form, which is faster and keeps full accuracy for points close to the
// plane of a distant face, where this form divides two small numbers (measured: ~1e-10
// errors at points ~1e-6 diagonal from a face's plane). Tests check the two agree.
//
// Inputs: a validated cage and a point x strictly inside, away from the surface.
// Outputs: omega[0..#V), psi[0..#T). Returns sum omega.
#pragma once

#include "cagebake/grids/cage.h"

namespace cagebake {

double greenCoordinatesLipmanForm(const Cage& cage, const Vec3& x, double* omega, double* psi);

}  // namespace cagebake
