// Recognises an already remeshed input: a mesh whose faces are exactly the
// canonical quadrisection hierarchy (spec/03) of some base mesh, as written by
// `nmc remesh`. The base is recovered from the corner rule of the numbering —
// child 4f+k of face f starts with corner k of f for k < 3 — and the whole
// face list is then compared with the rebuilt hierarchy, so anything else is
// refused rather than guessed.
#include "nmc/codec/encoder.h"

namespace nmc {

StatusOr<RemeshedInput> recognize_semi_regular(const TriMesh& mesh, int levels) {
  if (levels < 0 || levels > kMaxLevels) return NMC_FAILURE(kInvalidArgument, "levels must be in [0, %d]", kMaxLevels);
  const uint64_t block = uint64_t{1} << (2 * levels);  // 4^L fine faces per base face
  if (mesh.faces.empty() || mesh.faces.size() % block != 0)
    return NMC_FAILURE(kInvalidArgument, "%zu faces is not a multiple of 4^%d", mesh.faces.size(), levels);
  const size_t base_faces = mesh.faces.size() / block;
  std::vector<Face> faces(base_faces);
  uint32_t base_vertices = 0;
  for (size_t f = 0; f < base_faces; ++f) {
    for (int k = 0; k < 3; ++k) {
      // Descend into child k once, then child 0 down to the finest level.
      const uint64_t fine = levels == 0 ? f : f * block + static_cast<uint64_t>(k) * (block / 4);
      faces[f][k] = mesh.faces[fine][levels == 0 ? k : 0];
      if (faces[f][k] + 1 > base_vertices) base_vertices = faces[f][k] + 1;
    }
  }
  if (base_vertices > mesh.points.size()) return NMC_FAILURE(kInvalidArgument, "face index out of range");
  NMC_ASSIGN_OR_RETURN(Hierarchy h, build_hierarchy(faces, base_vertices, levels));
  const Level& finest = h.finest();
  if (finest.vertex_count != mesh.points.size() || finest.faces != mesh.faces)
    return NMC_FAILURE(kInvalidArgument, "the faces are not a canonical %d-level quadrisection hierarchy", levels);
  RemeshedInput out;
  out.base.points.assign(mesh.points.begin(), mesh.points.begin() + base_vertices);
  out.base.faces = std::move(faces);
  out.finest_points = mesh.points;
  out.hierarchy = std::move(h);
  return out;
}

}  // namespace nmc
