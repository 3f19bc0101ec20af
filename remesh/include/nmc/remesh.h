// nmc/remesh.h — the public header of nmc::remesh: mesh files in and out,
// validation, the Metro-style distance meter, and the normal-mesh remesher
// (Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000).
// Parts live in nmc/remesh/ and are included from here.
#pragma once

#include "nmc/codec.h"
#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/mesh_io.h"
#include "nmc/remesh/metro.h"
#include "nmc/remesh/normal_remesh.h"
#include "nmc/remesh/self_intersections.h"
#include "nmc/remesh/encode_mesh.h"
