// io::Frame from a live Simulation, and the compact file a frame is saved in
// (frames/frame_NNNNNN.wsf) so that `wetsilo render` can redraw a run.
//
// What make_frame copies:
//   particles  position, velocity, angular velocity, total force, radius;
//              contact_count = particle and wall contacts carrying a
//              compressive normal force; scalar = liquid bridges per particle
//              (scalar_name "bridges") for a bridge model, intact bonds per
//              particle ("bonds") for contact.model = "bond", unset when dry.
//   contacts   every pair with a compressive normal force (kind contact, the
//              force chains), every intact bond (kind bond) and every liquid
//              bridge (kind bridge): a touching bridged or bonded pair is
//              listed twice, once as a force-chain contact and once as the
//              bond or bridge, so that each kind can be drawn and filtered
//              on its own.
//   walls      every segment; the one named "gate" has is_gate, and active
//              false once opened; the outlet marker spans the gate.
//   probes     the given points, labelled "1".."n" (bottom first).
//   highlighted  the slots of the given particle ids (e.g. a jam arch);
//              ids no longer in the simulation are skipped.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "wetsilo/pictures/frame.hpp"
#include "wetsilo/sim/simulation.hpp"

namespace wetsilo::io {

Frame make_frame(const Simulation& sim, const std::vector<Vec>& probe_points, std::string phase,
                 const std::vector<ParticleId>& highlighted_ids);

/// The frame file, little-endian binary, every double stored exactly:
///   "WSFRAME1"  f64 time  str phase  str scalar_name  str scalar_unit
///   u32 n, n x {f64 x y radius vx vy omega fx fy scalar, i32 contact_count}
///   u32 n, n x {f64 x1 y1 x2 y2, u8 is_gate, u8 active}
///   u32 n, n x {u32 i j, f64 normal_force, u8 kind}
///   u32 n, n x {f64 x y, str label}
///   u32 n, n x {u32 highlighted}
///   u8 has_outlet [f64 x_left x_right y]
/// where str = u32 byte count + UTF-8 bytes. About 76 bytes a particle and
/// 17 a contact: 0.1 MB for the paper's 1000 disks.
std::string encode_frame(const Frame& frame);
/// Throws std::runtime_error naming `what` (e.g. the file) on a malformed buffer.
Frame decode_frame(const std::string& bytes, const std::string& what = "frame");

/// encode_frame to `path`, atomically; throws std::runtime_error.
void save_frame(const Frame& frame, const std::filesystem::path& path);
/// Throws std::runtime_error when the file is missing or malformed.
Frame load_frame(const std::filesystem::path& path);

}  // namespace wetsilo::io
