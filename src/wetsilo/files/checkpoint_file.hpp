// The checkpoint file of `wetsilo run --checkpoint-every` (checkpoint.bin in
// the output folder): a header (magic, format version), the run's input (the
// config file's text and name and the --set strings, so that a resumed run
// builds exactly the same spec, whatever happened to the file since), a hash
// of the resolved config, the run state of run_silo's on_checkpoint, and a
// hash of the whole. Written atomically (temp + rename): a checkpoint file is
// always a complete one. Reading rejects a truncated, corrupt or foreign file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace wetsilo {

/// 64-bit FNV-1a (a fingerprint, not a cryptographic hash).
std::uint64_t fnv1a64(std::string_view bytes);

struct Checkpoint {
  std::string config_name;  ///< the config path as given (messages, sources)
  std::string config_text;  ///< the config file's bytes
  std::vector<std::string> sets;
  std::uint64_t resolved_hash = 0;  ///< fnv1a64 of the resolved config text
  std::string state;                ///< run_silo's state
};

/// Throws std::runtime_error naming the path and the reason.
void write_checkpoint_file(const std::filesystem::path& path, const Checkpoint& c);
/// Throws std::runtime_error if the file is missing, damaged or not a checkpoint.
Checkpoint read_checkpoint_file(const std::filesystem::path& path);

}  // namespace wetsilo
