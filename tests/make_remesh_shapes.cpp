// Writes the generated development shapes used by tools/remesh-results.sh
// (closed, oriented meshes from tests/support/shapes.h) as OFF files into the
// directory given as the only argument.
#include <cstdio>
#include <string>

#include "nmc/remesh.h"
#include "shapes.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_remesh_shapes DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  struct Item {
    const char* name;
    nmc::TriMesh mesh;
  };
  Item items[] = {
      {"bumpy_sphere", nmc::test::bumpy_sphere(5, 0.08, 5.0)},
      {"bumpy_sphere_40k", nmc::test::bumpy_sphere(6, 0.08, 5.0)},
      {"torus", nmc::test::torus(120, 48)},
      {"genus3", nmc::test::genus_slab(3, 3, 10)},
      {"two_components", nmc::test::two_components(4)},
  };
  for (const Item& it : items) {
    std::string path = dir + "/" + it.name + ".off";
    nmc::Status st = nmc::write_mesh(path, it.mesh);
    if (!st.is_ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), st.to_string().c_str());
      return 1;
    }
    std::printf("%s %zu vertices %zu faces\n", path.c_str(), it.mesh.points.size(), it.mesh.faces.size());
  }
  return 0;
}
