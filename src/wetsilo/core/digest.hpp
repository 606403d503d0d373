// A 128-bit digest of a byte string (XXH3-128 of Debian's libxxhash): two
// states compared by their digests instead of kept whole (run_silo_group's
// shared discharges, silo/experiment.hpp). Not cryptographic: a chance
// collision of two different states has a probability near 2^-128.
#pragma once

#include <cstdint>
#include <string_view>

namespace wetsilo {

struct Digest {
  std::uint64_t low = 0, high = 0;
  bool operator==(const Digest&) const = default;
};

Digest digest_of(std::string_view bytes);

}  // namespace wetsilo
