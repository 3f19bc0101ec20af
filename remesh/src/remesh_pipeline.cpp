// The whole remesher: stages 1–2 (build_base_domain) then 3–7 (remesh_normal),
// Guskov et al., "Normal Meshes", SIGGRAPH 2000. Kept in its own translation
// unit so users of remesh_normal alone do not pull in the base-domain code.
#include <chrono>

#include "nmc/remesh/normal_remesh.h"

namespace nmc {

StatusOr<NormalRemeshResult> remesh_over_base_domain(const TriMesh& input, const BaseDomain& domain,
                                                     double domain_seconds, const NormalRemeshOptions& options) {
  NMC_ASSIGN_OR_RETURN(NormalRemeshResult res, remesh_normal(input, domain, options));
  res.stage_seconds.insert(res.stage_seconds.begin(), {"base_domain", domain_seconds});
  for (auto& s : res.stage_seconds)
    if (s.first == "total") s.second += domain_seconds;
  return res;
}

StatusOr<NormalRemeshResult> remesh_to_normal_mesh(const TriMesh& input, const BaseDomainOptions& domain_options,
                                                   const NormalRemeshOptions& options) {
  auto t0 = std::chrono::steady_clock::now();
  NMC_ASSIGN_OR_RETURN(BaseDomain domain, build_base_domain(input, domain_options));
  const double t_domain = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return remesh_over_base_domain(input, domain, t_domain, options);
}

}  // namespace nmc
