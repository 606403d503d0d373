// VTK XML PolyData (.vtp) files of a Frame, and a .pvd collection, for
// ParaView and VTK 9.
//
// ASCII XML (format="ascii"), Float64 coordinates written with the shortest
// representation that reads back to the same double, so positions round-trip
// exactly. 2D data sit in the z = 0 plane; vectors get z = 0 (the angular
// velocity is (0, 0, omega)). Each file is written to a temporary name and
// renamed into place, so a reader never sees half a file.
//
// What each file holds:
//   particles: Points = centres, one Vertex cell each; PointData radius,
//              velocity, angular_velocity, force, contact_count, highlighted
//              (1 for the jam arch) and, when Frame::scalar_name is set, the
//              scalar under that name. FieldData TimeValue.
//   walls:     one Line cell per segment; CellData is_gate, active.
//   contacts:  Points = all particle centres, one Line cell per contact;
//              CellData normal_force [N] and kind (0 contact, 1 bond, 2 bridge).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "wetsilo/pictures/frame.hpp"

namespace wetsilo::io {

void write_vtp_particles(const std::filesystem::path& path, const Frame& frame);
void write_vtp_walls(const std::filesystem::path& path, const Frame& frame);
void write_vtp_contacts(const std::filesystem::path& path, const Frame& frame);

/// A ParaView collection: (time, part, file) entries, rewritten in full and
/// atomically (temporary file + rename) by each write().
///
///   PvdWriter pvd("out/run.pvd");
///   write_vtp_particles("out/particles_000010.vtp", frame);
///   pvd.add(frame.time, "particles_000010.vtp");   // relative to the .pvd's folder
///   pvd.write();
class PvdWriter {
 public:
  explicit PvdWriter(std::filesystem::path pvd_path);

  /// `file` is stored as given: make it relative to the .pvd's folder so that
  /// the output folder can be moved. `part` separates data sets of one time
  /// (e.g. 0 particles, 1 contacts, 2 walls).
  void add(double time, const std::filesystem::path& file, int part = 0);
  void write() const;

  const std::filesystem::path& path() const { return path_; }
  std::size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    double time;
    int part;
    std::string file;
  };
  std::filesystem::path path_;
  std::vector<Entry> entries_;
};

}  // namespace wetsilo::io
