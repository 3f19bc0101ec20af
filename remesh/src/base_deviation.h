// The input's vertex masses and base_deviation's term, shared by
// base_deviation (base_deviation.cpp), the automatic size's deviation of a
// MAPS state and base_face_surface_areas (base_domain.cpp).
#pragma once

#include <vector>

#include "nmc/remesh/base_domain.h"

namespace nmc {

// A third of the area of every input face at each vertex.
std::vector<double> vertex_masses(const TriMesh& input);

// One term of base_deviation: |x − (b0·p0 + b1·p1 + b2·p2)| over the side of
// the equilateral triangle with (p0, p1, p2)'s area, sqrt(4·area/√3); false
// (no scale) for a degenerate triangle.
bool relative_distance(const Vec3& p0, const Vec3& p1, const Vec3& p2, const double* b, const Vec3& x, double& r);

}  // namespace nmc
