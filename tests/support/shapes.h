// Closed test shapes generated in code, so tests are deterministic and need no
// files: icosphere, torus, voxel-built genus-g solids, a bumpy sphere, and a
// two-component mesh. All are closed, manifold and oriented outward.
#pragma once

#include <array>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc::test {

TriMesh tetrahedron();                                  // 4 vertices, corners of the unit simplex
TriMesh icosahedron();                                  // 12 vertices, radius 1
TriMesh icosphere(int subdivisions, double radius = 1.0);  // 10·4^s + 2 vertices
TriMesh torus(int major_segments, int minor_segments, double major_radius = 1.0, double minor_radius = 0.35);
// Boundary surface of a union of unit voxels (cells must not touch only along
// an edge or a corner), smoothed and midpoint-subdivided. genus_slab(g) is a
// 1-voxel-thick slab with g holes in a row.
TriMesh voxel_surface(const std::vector<std::array<int, 3>>& cells);
TriMesh genus_slab(int holes, int subdivisions = 2, int smoothing_iterations = 10);
TriMesh bumpy_sphere(int subdivisions, double amplitude = 0.08, double frequency = 5.0);
TriMesh two_components(int subdivisions);  // an icosphere and a torus beside it

TriMesh subdivide_midpoint(const TriMesh& mesh);        // 1→4 split, positions unchanged
void laplacian_smooth(TriMesh& mesh, int iterations, double lambda = 0.5);
TriMesh translated(TriMesh mesh, const Vec3& offset);
TriMesh merged(const TriMesh& a, const TriMesh& b);

}  // namespace nmc::test
