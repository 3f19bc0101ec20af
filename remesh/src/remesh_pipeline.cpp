// The whole remesher: stages 1–2 (build_base_domain, then the base edge splits
// of base_split.h, the flips of base_flips.h and the relocation of base_relocate.h) then 3–7 (remesh_normal), Guskov et al., "Normal Meshes",
// SIGGRAPH 2000. Kept in its own translation unit so users of remesh_normal
// alone do not pull in the base-domain code.
#include <chrono>

#include "nmc/remesh/normal_remesh.h"

namespace nmc {

Status improve_base(const TriMesh& input, BaseDomain& domain, const NormalRemeshOptions& options,
                    BaseFlipStats* flip_stats, BaseRelocateStats* relocate_stats, BaseSplitStats* split_stats) {
  if (!options.base_split.after_flips) NMC_RETURN_IF_ERROR(split_base_edges(input, domain, options.base_split, split_stats));
  NMC_RETURN_IF_ERROR(improve_base_shape(input, domain, options.base_flips, flip_stats));
  if (options.base_split.after_flips) NMC_RETURN_IF_ERROR(split_base_edges(input, domain, options.base_split, split_stats));
  return relocate_base_vertices(input, domain, options.base_relocate, relocate_stats);
}

StatusOr<NormalRemeshResult> remesh_over_base_domain(const TriMesh& input, BaseDomain domain, double domain_seconds,
                                                     const NormalRemeshOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  NMC_RETURN_IF_ERROR(improve_base(input, domain, options));
  const double t_flips = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  NMC_ASSIGN_OR_RETURN(NormalRemeshResult res, remesh_normal(input, domain, options));
  res.stage_seconds.insert(res.stage_seconds.begin(), {{"base_domain", domain_seconds}, {"base_flips", t_flips}});
  for (auto& s : res.stage_seconds)
    if (s.first == "total") s.second += domain_seconds + t_flips;
  return res;
}

StatusOr<NormalRemeshResult> remesh_to_normal_mesh(const TriMesh& input, const BaseDomainOptions& domain_options,
                                                   const NormalRemeshOptions& options) {
  auto t0 = std::chrono::steady_clock::now();
  NMC_ASSIGN_OR_RETURN(BaseDomain domain, build_base_domain(input, domain_options));
  const double t_domain = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return remesh_over_base_domain(input, std::move(domain), t_domain, options);
}

}  // namespace nmc
