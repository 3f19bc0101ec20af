// Mesh files in (parsed by this project, remesh/src/mesh_read_*.cpp) and out, surface-preserving cleaning, and
// validation of closed 2-manifold triangle meshes with one-line errors that
// name the problem and where ("non-manifold edge between vertices 17 and 42").
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "nmc/codec/mesh.h"
#include "nmc/format/status.h"

namespace nmc {

// What read_mesh() changed. None of it changes the surface.
struct MeshCleanReport {
  size_t merged_vertices = 0;                // exactly coincident positions merged into one (STL)
  size_t dropped_degenerate_faces = 0;       // zero-area faces (repeated index or collinear corners)
  size_t dropped_duplicate_faces = 0;        // same vertex set as an earlier face
  size_t triangulated_polygons = 0;          // faces with more than 3 corners, fan-split
  size_t unreferenced_vertices_removed = 0;  // vertices no face uses
};

// Counts and genus of a triangle mesh. genus is meaningful only for a closed
// manifold (otherwise it is computed from the Euler characteristic anyway).
struct SurfaceTopology {
  size_t vertices = 0, edges = 0, faces = 0, components = 0;
  std::vector<int> genus_per_component;  // in order of each component's first face
  int genus = 0;                         // sum over components
  bool closed_manifold = false;
};

// Reads OBJ, OFF, PLY (ASCII and binary) or STL (ASCII and binary), chosen by
// the extension (case-insensitive), and cleans it (see MeshCleanReport).
// "-" reads standard input, sniffing the format (OFF, PLY, OBJ, STL).
// Errors (one line, naming the problem and where): missing file
// (kIoError), unknown extension (kInvalidArgument), parse failure,
// "vertex 12 has a non-finite coordinate", "face 7 references vertex 99 but
// the mesh has 50 vertices", "mesh is empty" (kCorrupt).
// Does NOT require a closed manifold: call validate_closed_manifold() for that.
// Faces OpenMesh would refuse (non-manifold) are kept, so validation can
// name them.
StatusOr<TriMesh> read_mesh(const std::string& path, MeshCleanReport* report = nullptr);

// Writes OBJ, OFF (ASCII, %.17g: exact doubles) or PLY (binary little-endian,
// double coordinates) by extension. kInvalidArgument for an unknown
// extension, kIoError when the file cannot be written. Writes the path
// directly; callers wanting atomicity write to a temporary name and rename.
Status write_mesh(const std::string& path, const TriMesh& mesh);

// kInvalidArgument unless write_mesh can write `path`'s extension: for
// commands to refuse a bad output name before their work, not after it.
Status check_mesh_output_path(const std::string& path);

// Checks that the mesh is a closed, consistently oriented 2-manifold (several
// components allowed), working on the index lists directly. The first problem
// found is returned as kCorrupt with one of these messages:
//   "mesh is empty", "vertex 12 has a non-finite coordinate",
//   "face 7 references vertex 99 but the mesh has 50 vertices",
//   "face 7 repeats vertex 3", "non-manifold edge between vertices 17 and 42",
//   "boundary edge between vertices 3 and 4 (open surfaces are not supported yet)",
//   "inconsistent orientation at edge between vertices 5 and 6",
//   "non-manifold vertex 9", "vertex 9 is not used by any face".
// If topology is given it is filled in as far as possible, also on failure.
Status validate_closed_manifold(const TriMesh& mesh, SurfaceTopology* topology = nullptr);

// Counts, components and genus (Euler characteristic per component) for
// reporting; closed_manifold is the result of validate_closed_manifold().
SurfaceTopology surface_topology(const TriMesh& mesh);

}  // namespace nmc
