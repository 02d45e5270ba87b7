// Lipman's closed-form triangle integral GCTriInt (methods.md section 3, the corrected
// routine with the log term), rewritten without catastrophic cancellation: half-angle
// forms instead of (1 - cos)^2, angles from atan2, one logarithm instead of two.
// Used by the reference evaluation in green_lipman.h.
#pragma once

#include <cmath>

#include "cagebake/grids/vec3.h"

namespace cagebake::detail {

constexpr double kPi = 3.14159265358979323846;
// Sub-triangles thinner than this (sin of the angle at v1) have zero area and contribute 0.
constexpr double kCollinear = 1e-12;

// 1 + cos x and 1 - cos x from sin x and cos x, each without cancellation.
inline void onePlusMinusCos(double s, double c, double& onePlus, double& oneMinus) {
  if (c >= 0.0) {
    onePlus = 1.0 + c;
    oneMinus = s * s / onePlus;
  } else {
    oneMinus = 1.0 - c;
    onePlus = s * s / oneMinus;
  }
}

// GCTriInt(p, v1, v2, 0) of methods.md: -1/(4 pi) times the integral of 1/|y| over the
// triangle (p, v1, v2), where p is the foot of the origin on the plane (so c = |p|^2 is the
// squared distance from the origin to that plane). Returns a value <= 0.
inline double gcTriInt(const Vec3& p, const Vec3& v1, const Vec3& v2) {
  const Vec3 a = v2 - v1, b = p - v1, g = b - a;  // g = p - v2
  const double la = norm(a), lb = norm(b), lg = norm(g);
  const double cr = norm(cross(a, b));  // twice the area; |a x b| = |a x g| = |b x g|
  if (!(cr > kCollinear * la * lb) || !(lg > 0.0)) return 0.0;
  const double lambda = (cr / la) * (cr / la);  // squared distance from p to the edge line
  // alpha at v1, gamma at v2, beta at p (alpha + beta + gamma = pi).
  const double sinA = cr / (la * lb), cosA = dot(a, b) / (la * lb);
  const double sinG = cr / (la * lg), cosG = -dot(a, g) / (la * lg);
  const double beta = std::atan2(cr, dot(b, g));
  const double c = dot(p, p);
  const double sqrtC = std::sqrt(c);

  double opA, omA, opG, omG;
  onePlusMinusCos(sinA, cosA, opA, omA);
  onePlusMinusCos(sinG, cosG, opG, omG);
  // theta1 = pi - alpha: S = sinA, C = -cosA, 1 - C = opA, 1 + C = omA.
  // theta2 = gamma:      S = sinG, C = cosG,  1 - C = omG, 1 + C = opG.
  auto atanTerm = [&](double S, double C) {
    return c > 0.0 ? std::atan(sqrtC * C / std::sqrt(lambda + S * S * c)) : 0.0;
  };
  // log( S^2/(1-C)^2 * (1 - 2cC / (c(1+C) + lambda + R)) ), with S^2/(1-C)^2 = (1+C)/(1-C)
  // and 1 - 2cC/(...) = (c(1-C) + lambda + R) / (c(1+C) + lambda + R); the common factor
  // 2 sqrt(lambda) cancels in the difference of the two terms.
  auto logRatio = [&](double S, double omC, double opC) {
    const double R = std::sqrt(lambda * lambda + lambda * c * S * S);
    return (opC / omC) * (c * omC + lambda + R) / (c * opC + lambda + R);
  };
  const double atanDiff = atanTerm(sinA, -cosA) - atanTerm(sinG, cosG);
  const double logDiff = std::log(logRatio(sinA, opA, omA) / logRatio(sinG, omG, opG));
  // I(theta) = -1/2 [2 sqrt(c) atan(...) + sqrt(lambda) log(...)] (sign(S) = +1 here).
  const double iDiff = -sqrtC * atanDiff - 0.5 * std::sqrt(lambda) * logDiff;
  return -std::abs(iDiff - sqrtC * beta) / (4.0 * kPi);
}

// GCTriInt(0, a, b, 0): the same integral over the triangle (origin, a, b) whose apex is
// the evaluation point itself; symmetric in a and b, so each cage edge computes it once.
// Equals -sqrt(lambda)/(4 pi) |log(tan(alpha/2) tan(gamma/2))| with alpha, gamma the base
// angles at a and b and sqrt(lambda) the distance from the origin to the edge line.
inline double gcEdgeInt(const Vec3& a, const Vec3& b) {
  const Vec3 e = b - a;
  const double le = norm(e), la = norm(a), lb = norm(b);
  const double cr = norm(cross(e, a));
  if (!(cr > kCollinear * le * la) || !(lb > 0.0)) return 0.0;
  // tan(x/2) = sin x / (1 + cos x) = (1 - cos x) / sin x, whichever is cancellation-free.
  auto tanHalf = [](double s, double c) { return c >= 0.0 ? s / (1.0 + c) : (1.0 - c) / s; };
  const double sinA = cr / (le * la), cosA = -dot(e, a) / (le * la);  // at a: between b - a and -a
  const double sinB = cr / (le * lb), cosB = dot(e, b) / (le * lb);   // at b: between a - b and -b
  const double height = cr / le;
  return -height * std::abs(std::log(tanHalf(sinA, cosA) * tanHalf(sinB, cosB))) / (4.0 * kPi);
}

}  // namespace cagebake::detail
