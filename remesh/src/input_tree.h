// Closest-point and line queries against the input mesh (CGAL AABB_tree behind
// a pimpl): the flipped-face count and naive piercing. Internal to nmc_remesh.
#pragma once

#include <memory>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc::detail {

class InputTree {
 public:
  explicit InputTree(const TriMesh& mesh);
  ~InputTree();
  InputTree(const InputTree&) = delete;
  InputTree& operator=(const InputTree&) = delete;

  // Face of the mesh closest to p.
  uint32_t closest_face(const Vec3& p) const;
  // Point of the mesh closest to p.
  Vec3 closest_point(const Vec3& p) const;
  // Parameters t of every intersection of the line s + t·d with the mesh.
  std::vector<double> line_hits(const Vec3& s, const Vec3& d) const;

  struct Impl;  // public only for the search in input_tree.cpp

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace nmc::detail
