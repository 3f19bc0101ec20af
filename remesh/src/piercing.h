// Stage 6 of Guskov et al., "Normal Meshes" (SIGGRAPH 2000): piercing the
// input with the line through the Butterfly point along the coarse normal,
// restricted to the two patches beside the edge, hits resolved by parameter
// distance, and the aperture test. Internal to nmc_remesh.
#pragma once

#include <vector>

#include "nmc/codec/hierarchy.h"
#include "param_charts.h"
#include "param_overlay.h"

namespace nmc::detail {

// Where the parameter points of the level-j vertices are.
struct PierceContext {
  const BaseCharts* charts = nullptr;
  const Overlay* overlay = nullptr;
  const Level* level = nullptr;
  int j = 0;                               // level index: level faces descend from base face f >> 2j
  const std::vector<Vec3>* points = nullptr;       // level-j points
  const std::vector<BaryPoint>* params = nullptr;  // level-j parameter points
};

struct PierceResult {
  Vec3 s, n;                 // Butterfly point and coarse normal
  bool hit = false;          // a hit inside the two patches (representable in both charts)
  bool accepted = false;     // hit passed the aperture
  Vec3 q;                    // the hit
  BaryPoint q_param;         // its parameter point
  double q_offset = 0;       // (q - s)·n
  Vec3 mid;                  // surface point at the parametric midpoint
  BaryPoint mid_param;       // the parametric midpoint v, u(v) = (u(a) + u(c)) / 2
  double aperture_ratio = 0;  // |u(q) - u(v)| / |u(a) - u(v)|
  // With `closest_midpoint`: the point of the two faces' region R closest to
  // the edge's 3D midpoint (a + c)/2 and its parameter, a fallback that stays
  // consistent with the parameterization but follows the surface's lengths
  // where the parameterization stretches them.
  bool near_found = false;
  Vec3 near;
  BaryPoint near_param;
  double near_ratio = 0;  // |u(near) - u(v)| / |u(a) - u(v)|
};

// κ >= 1 accepts every hit.
PierceResult pierce_edge(const PierceContext& ctx, uint32_t edge, double kappa, bool closest_midpoint = false);

// Closest point of triangle (a, b, c) to p as barycentrics (Ericson, Real-Time
// Collision Detection, §5.1.5); returns the squared distance.
double closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, double bary[3]);

// Position in base face f's chart of a parameter point (throws if it is not representable there).
Vec2 chart_point(const BaseCharts& charts, uint32_t f, const BaryPoint& p);

}  // namespace nmc::detail
