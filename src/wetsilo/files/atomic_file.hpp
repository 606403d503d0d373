// Files that are either complete or absent: written to a temporary name in
// the same folder, flushed to disk, then renamed over the target.
#pragma once

#include <filesystem>
#include <string_view>

namespace wetsilo {

/// Throws std::runtime_error naming the path and the system's reason.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);
/// Creates the folder (and parents); throws with a clear message if it cannot be written.
void ensure_writable_dir(const std::filesystem::path& dir);

}  // namespace wetsilo
