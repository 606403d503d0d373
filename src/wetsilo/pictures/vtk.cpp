#include "wetsilo/pictures/vtk.hpp"

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>

namespace wetsilo::io {

namespace {

/// Shortest round-trip text of a double; VTK's reader cannot parse "inf"/"nan"
/// reliably, so non-finite values are written as 0 (they are bugs upstream).
std::string num(double v) { return std::isfinite(v) ? fmt::format("{}", v) : std::string("0"); }

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

/// Writes `text` to `path` through a temporary file and a rename.
void write_atomically(const std::filesystem::path& path, const std::string& text) {
  auto tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("vtk: cannot open " + tmp.string() + " for writing");
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("vtk: cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    throw std::runtime_error("vtk: cannot rename " + tmp.string() + " to " + path.string() + ": " +
                             ec.message());
  }
}

/// Builds one <Piece> of PolyData.
class PolyDataText {
 public:
  PolyDataText(std::size_t points, std::size_t verts, std::size_t lines, double time) {
    s_ = "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\">\n<PolyData>\n";
    s_ += fmt::format(
        "<FieldData>\n<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
        "format=\"ascii\">{}</DataArray>\n</FieldData>\n",
        num(time));
    s_ += fmt::format(
        "<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" "
        "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
        points, verts, lines);
  }
  void open(const char* section) { s_ += fmt::format("<{}>\n", section); }
  void close(const char* section) { s_ += fmt::format("</{}>\n", section); }

  template <class Get>
  void array(const char* type, const std::string& name, int components, std::size_t n, Get get) {
    s_ += fmt::format("<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" "
                      "format=\"ascii\">\n",
                      type, xml_escape(name), components);
    for (std::size_t i = 0; i < n; ++i) {
      s_ += get(i);
      s_ += '\n';
    }
    s_ += "</DataArray>\n";
  }
  /// `n_cells` cells of `per_cell` points each; connectivity(k) is the k-th of
  /// the n_cells * per_cell point indices.
  template <class Get>
  void cells(std::size_t n_cells, std::size_t per_cell, Get connectivity) {
    array("Int64", "connectivity", 1, n_cells * per_cell, connectivity);
    array("Int64", "offsets", 1, n_cells,
          [per_cell](std::size_t i) { return fmt::format("{}", (i + 1) * per_cell); });
  }
  std::string finish() {
    s_ += "</Piece>\n</PolyData>\n</VTKFile>\n";
    return std::move(s_);
  }

 private:
  std::string s_;
};

std::string vec3(double x, double y, double z) {
  return num(x) + ' ' + num(y) + ' ' + num(z);
}

void points_of_particles(PolyDataText& t, const Frame& f) {
  t.open("Points");
  t.array("Float64", "Points", 3, f.particles.size(), [&](std::size_t i) {
    return vec3(f.particles[i].x, f.particles[i].y, 0.0);
  });
  t.close("Points");
}

}  // namespace

void write_vtp_particles(const std::filesystem::path& path, const Frame& frame) {
  const auto& ps = frame.particles;
  const std::size_t n = ps.size();
  std::vector<char> highlighted(n, 0);
  for (auto idx : frame.highlighted) {
    if (idx < n) highlighted[idx] = 1;
  }
  PolyDataText t(n, n, 0, frame.time);
  t.open("PointData Scalars=\"radius\" Vectors=\"velocity\"");
  t.array("Float64", "radius", 1, n, [&](std::size_t i) { return num(ps[i].radius); });
  t.array("Float64", "velocity", 3, n, [&](std::size_t i) { return vec3(ps[i].vx, ps[i].vy, 0.0); });
  t.array("Float64", "angular_velocity", 3, n,
          [&](std::size_t i) { return vec3(0.0, 0.0, ps[i].omega); });
  t.array("Float64", "force", 3, n, [&](std::size_t i) { return vec3(ps[i].fx, ps[i].fy, 0.0); });
  t.array("Int32", "contact_count", 1, n,
          [&](std::size_t i) { return fmt::format("{}", ps[i].contact_count); });
  t.array("UInt8", "highlighted", 1, n,
          [&](std::size_t i) { return fmt::format("{}", static_cast<int>(highlighted[i])); });
  if (!frame.scalar_name.empty()) {
    t.array("Float64", frame.scalar_name, 1, n, [&](std::size_t i) { return num(ps[i].scalar); });
  }
  t.close("PointData");
  points_of_particles(t, frame);
  t.open("Verts");
  t.cells(n, 1, [](std::size_t i) { return fmt::format("{}", i); });
  t.close("Verts");
  write_atomically(path, t.finish());
}

void write_vtp_walls(const std::filesystem::path& path, const Frame& frame) {
  const auto& ws = frame.walls;
  const std::size_t n = ws.size();
  PolyDataText t(2 * n, 0, n, frame.time);
  t.open("CellData");
  t.array("Int32", "is_gate", 1, n, [&](std::size_t i) { return ws[i].is_gate ? "1" : "0"; });
  t.array("Int32", "active", 1, n, [&](std::size_t i) { return ws[i].active ? "1" : "0"; });
  t.close("CellData");
  t.open("Points");
  t.array("Float64", "Points", 3, 2 * n, [&](std::size_t k) {
    const auto& w = ws[k / 2];
    return k % 2 == 0 ? vec3(w.x1, w.y1, 0.0) : vec3(w.x2, w.y2, 0.0);
  });
  t.close("Points");
  t.open("Lines");
  t.cells(n, 2, [](std::size_t k) { return fmt::format("{}", k); });
  t.close("Lines");
  write_atomically(path, t.finish());
}

void write_vtp_contacts(const std::filesystem::path& path, const Frame& frame) {
  const std::size_t np = frame.particles.size();
  std::vector<const FrameContact*> cs;
  cs.reserve(frame.contacts.size());
  for (const auto& c : frame.contacts) {
    if (c.i >= np || c.j >= np) {
      throw std::invalid_argument(fmt::format(
          "write_vtp_contacts: contact ({}, {}) refers to a particle beyond the {} in the frame",
          c.i, c.j, np));
    }
    cs.push_back(&c);
  }
  const std::size_t n = cs.size();
  PolyDataText t(np, 0, n, frame.time);
  t.open("CellData Scalars=\"normal_force\"");
  t.array("Float64", "normal_force", 1, n, [&](std::size_t k) { return num(cs[k]->normal_force); });
  t.array("Int32", "kind", 1, n,
          [&](std::size_t k) { return fmt::format("{}", static_cast<int>(cs[k]->kind)); });
  t.close("CellData");
  points_of_particles(t, frame);
  t.open("Lines");
  t.cells(n, 2, [&](std::size_t k) {
    return fmt::format("{}", k % 2 == 0 ? cs[k / 2]->i : cs[k / 2]->j);
  });
  t.close("Lines");
  write_atomically(path, t.finish());
}

PvdWriter::PvdWriter(std::filesystem::path pvd_path) : path_(std::move(pvd_path)) {}

void PvdWriter::add(double time, const std::filesystem::path& file, int part) {
  entries_.push_back({time, part, file.generic_string()});
}

void PvdWriter::write() const {
  std::string s =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "<Collection>\n";
  for (const auto& e : entries_) {
    s += fmt::format("<DataSet timestep=\"{}\" group=\"\" part=\"{}\" file=\"{}\"/>\n",
                     num(e.time), e.part, xml_escape(e.file));
  }
  s += "</Collection>\n</VTKFile>\n";
  write_atomically(path_, s);
}

}  // namespace wetsilo::io
