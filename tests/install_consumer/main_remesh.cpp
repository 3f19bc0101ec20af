// Links nmc::remesh: its private dependencies must be found through nmcConfig.cmake.
#include <cstdio>

#include "nmc/remesh.h"

int main() {
  nmc::BoundingBox box = nmc::bounding_box({{0, 0, 0}, {3, 4, 0}});
  std::printf("diagonal %g\n", box.diagonal());
  return box.diagonal() == 5.0 ? 0 : 1;
}
