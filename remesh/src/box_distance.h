// box_distance.h — squared distance from a point to an axis-aligned box, for
// the AABB-tree traversals of the metro (metro.cpp) and the input tree
// (input_tree.cpp). Summed over x, y, z in that order, as CGAL's sphere-box
// test (do_intersect_sphere_box_3) sums it, so a traversal pruned with it
// visits the nodes CGAL's own would.
#pragma once

#include <CGAL/Bbox_3.h>

namespace nmc::detail {

template <class Point>
double box_squared_distance(const Point& p, const CGAL::Bbox_3& b) {
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    double d = 0;
    if (p[i] < b.min(i)) d = b.min(i) - p[i];
    else if (p[i] > b.max(i)) d = p[i] - b.max(i);
    d2 += d * d;
  }
  return d2;
}

}  // namespace nmc::detail
