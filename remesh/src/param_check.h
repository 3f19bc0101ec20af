// The parts of compute_curves and check_parameterization (base_domain.h) that
// the base shape passes (base_edit.h) call many times on one input: the
// input's half-edges built once, the Euler characteristics (which no edit
// changes) skipped. Internal to nmc_remesh.
#pragma once

#include "maps_geometry.h"
#include "nmc/remesh/base_domain.h"

namespace nmc {

// compute_curves with the input's half-edges given (maps::HalfEdges(input)).
void compute_curves(const TriMesh& input, const maps::HalfEdges& input_halfedges, BaseDomain& domain);

// check_parameterization; base_euler and input_euler left 0 unless `euler`.
ParamCheck check_parameterization(const TriMesh& input, const BaseDomain& domain, bool euler);

}  // namespace nmc
