// Decoder options for fuzzing: the default limits allow meshes of 2^26
// vertices, which would make each execution slow; these keep every input
// cheap while still exercising every limit check.
#pragma once

#include "nmc/codec/decoder.h"

namespace nmc::fuzz {

inline DecoderOptions fuzz_decoder_options() {
  DecoderOptions o;
  o.limits.max_file_bytes = uint64_t(1) << 24;
  o.limits.max_chunk_bytes = uint64_t(1) << 22;
  o.limits.max_base_vertices = 1u << 12;
  o.limits.max_levels = 8;
  o.limits.max_output_vertices = uint64_t(1) << 17;
  return o;
}

}  // namespace nmc::fuzz
