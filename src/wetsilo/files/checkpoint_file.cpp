#include "wetsilo/files/checkpoint_file.hpp"

#include <fstream>
#include <iterator>
#include <stdexcept>

#include <fmt/format.h>

#include "wetsilo/core/binary_io.hpp"
#include "wetsilo/files/atomic_file.hpp"

namespace wetsilo {
namespace {
constexpr std::string_view kMagic = "WETSILO-CHECKPOINT\n";
constexpr std::uint32_t kVersion = 1;
}  // namespace

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

void write_checkpoint_file(const std::filesystem::path& path, const Checkpoint& c) {
  BinaryWriter w;
  w.put<std::uint32_t>(kVersion);
  w.put_string(c.config_name);
  w.put_string(c.config_text);
  w.put<std::uint64_t>(c.sets.size());
  for (const auto& s : c.sets) w.put_string(s);
  w.put(c.resolved_hash);
  w.put_string(c.state);
  const std::uint64_t h = fnv1a64(w.bytes());
  w.put(h);
  write_file_atomic(path, std::string(kMagic) + w.bytes());
}

Checkpoint read_checkpoint_file(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(fmt::format("no checkpoint {} (write one with --checkpoint-every T)", path.string()));
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto bad = [&](const char* why) {
    return std::runtime_error(fmt::format("checkpoint {} cannot be used: {}", path.string(), why));
  };
  if (bytes.compare(0, kMagic.size(), kMagic) != 0) throw bad("not a wetsilo checkpoint");
  const std::string_view body = std::string_view(bytes).substr(kMagic.size());
  if (body.size() < 12) throw bad("truncated");
  std::uint64_t h = 0;
  BinaryReader(body.substr(body.size() - 8)).get(h);
  if (h != fnv1a64(body.substr(0, body.size() - 8))) throw bad("damaged or truncated (hash mismatch)");
  Checkpoint c;
  try {
    BinaryReader r(body.substr(0, body.size() - 8));
    if (r.get<std::uint32_t>() != kVersion) throw std::runtime_error("written by another version of wetsilo");
    c.config_name = r.get_string();
    c.config_text = r.get_string();
    const auto n = r.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < n; ++k) c.sets.push_back(r.get_string());
    r.get(c.resolved_hash);
    c.state = r.get_string();
    if (!r.at_end()) throw std::runtime_error("trailing bytes");
  } catch (const std::runtime_error& e) {
    throw bad(e.what());
  }
  return c;
}

}  // namespace wetsilo
