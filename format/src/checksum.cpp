// XXH32 (seed 0) for the container's checksums (spec/01 §6), from Debian's
// libxxhash-dev, inlined here only so nothing else sees xxhash.h.
#include "nmc/format/container.h"

#define XXH_INLINE_ALL
#include <xxhash.h>

namespace nmc {

uint32_t checksum32(const uint8_t* data, size_t size) {
  static const uint8_t kEmpty = 0;
  return static_cast<uint32_t>(XXH32(size ? data : &kEmpty, size, 0));
}

}  // namespace nmc
