// Links only nmc::decoder: proves the decoder-only target installs and works.
#include <cstdio>

#include "nmc/codec.h"

int main() {
  nmc::Status s = NMC_FAILURE(kCorrupt, "consumer %d", 1);
  nmc::TriMesh mesh;
  mesh.points.push_back({1, 2, 3});
  const bool ok = !s.is_ok() && s.code() == nmc::StatusCode::kCorrupt && mesh.points.size() == 1;
  std::printf("%s\n", ok ? "consumer ok" : "consumer FAILED");
  return ok ? 0 : 1;
}
