#include "wetsilo/core/digest.hpp"

#include <xxhash.h>

namespace wetsilo {

Digest digest_of(std::string_view bytes) {
  const XXH128_hash_t h = XXH3_128bits(bytes.data(), bytes.size());
  return {h.low64, h.high64};
}

}  // namespace wetsilo
