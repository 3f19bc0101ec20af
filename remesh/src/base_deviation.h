// How far a base is from the input surface it carries (base_deviation in
// nmc/remesh/base_domain.h), over any set of input vertices: the automatic
// base size measures each candidate component base with it.
#pragma once

#include <cstdint>
#include <vector>

#include "nmc/remesh/base_domain.h"

namespace nmc {

// A third of the area of every input face at each vertex.
std::vector<double> vertex_masses(const TriMesh& input);

// Mass-weighted RMS over verts[i] (input vertex ids) of |x − Π(x)| / edge,
// Π(x) = the point param[i] of the base (base_points, base_faces), edge = the
// side of an equilateral triangle with the area of that base face. 0 if the
// vertices carry no mass.
double relative_deviation(const TriMesh& input, const std::vector<double>& mass, const std::vector<uint32_t>& verts,
                          const std::vector<BaryPoint>& param, const std::vector<Vec3>& base_points,
                          const std::vector<Face>& base_faces);

}  // namespace nmc
