// The input's vertex masses, shared by base_deviation (base_deviation.cpp)
// and base_face_surface_areas (base_domain.cpp).
#pragma once

#include <vector>

#include "nmc/remesh/base_domain.h"

namespace nmc {

// A third of the area of every input face at each vertex.
std::vector<double> vertex_masses(const TriMesh& input);

}  // namespace nmc
