// nmc/codec.h — the public header of nmc::codec: the plain mesh types, the
// modified Butterfly predictor and coarse-level normal (shared with the
// remesher), the unlifted Butterfly wavelet transform, and the embedded
// coefficient coder. Parts live in nmc/codec/ and are included from here.
#pragma once

#include "nmc/format.h"
#include "nmc/codec/mesh.h"
#include "nmc/codec/base_mesh.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/codec/transform.h"
#include "nmc/codec/zerotree.h"
#include "nmc/codec/encoder.h"
#include "nmc/codec/decoder.h"
