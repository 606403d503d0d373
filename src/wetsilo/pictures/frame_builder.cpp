#include "wetsilo/pictures/frame_builder.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <variant>

#include <fmt/format.h>

namespace wetsilo::io {

static_assert(std::endian::native == std::endian::little, "frame files are written in the machine's byte order");

namespace {

constexpr char kMagic[] = "WSFRAME1";
constexpr std::size_t kMagicSize = sizeof(kMagic) - 1;

}  // namespace

Frame make_frame(const Simulation& sim, const std::vector<Vec>& probe_points, std::string phase,
                 const std::vector<ParticleId>& highlighted_ids) {
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  Frame f;
  f.time = sim.time();
  f.phase = std::move(phase);
  // What the law draws as its links (bonds, bridges), as the law names them.
  if (sim.law().drawn_flag() != 0) f.scalar_name = std::string(sim.law().drawn_name());
  const std::uint32_t cohesion_flag = sim.law().drawn_flag();

  f.particles.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    FrameParticle& q = f.particles[i];
    q.x = p.position[i].x;
    q.y = p.position[i].y;
    q.radius = p.radius[i];
    q.vx = p.velocity[i].x;
    q.vy = p.velocity[i].y;
    q.omega = p.angular_velocity[i];
    q.fx = p.force[i].x;
    q.fy = p.force[i].y;
  }

  const ContactList& pl = sim.pair_contacts();
  if (pl.first.size() == n + 1) {
    const std::vector<double> normal = sim.pair_normal_forces();
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = pl.first[i]; k < pl.first[i + 1]; ++k) {
        const std::uint32_t j = pl.partner[k];
        const double fn = normal[k];
        const ContactHistory& h = pl.history[k];
        const auto si = static_cast<std::uint32_t>(i);
        if (fn > 0.0) {
          f.contacts.push_back({si, j, fn, ContactKind::contact});
          ++f.particles[i].contact_count;
          ++f.particles[j].contact_count;
        }
        if (h.has(ContactHistory::kBonded)) f.contacts.push_back({si, j, fn, ContactKind::bond});
        if (h.has(ContactHistory::kBridge)) f.contacts.push_back({si, j, fn, ContactKind::bridge});
        if (cohesion_flag != 0 && h.has(cohesion_flag)) {
          f.particles[i].scalar += 1.0;
          f.particles[j].scalar += 1.0;
        }
      }
  }
  const ContactList& wl = sim.wall_contacts();
  const WallLoads& loads = sim.wall_loads();
  if (wl.first.size() == n + 1 && loads.size() == wl.size())
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = wl.first[i]; k < wl.first[i + 1]; ++k)
        if (loads.normal_force[k] > 0.0) ++f.particles[i].contact_count;

  for (const Segment& s : sim.walls()) {
    const bool gate = s.name == "gate";
    f.walls.push_back({s.a.x, s.a.y, s.b.x, s.b.y, gate, s.active});
    if (gate) f.outlet = FrameOutlet{std::min(s.a.x, s.b.x), std::max(s.a.x, s.b.x), 0.5 * (s.a.y + s.b.y)};
  }
  for (std::size_t k = 0; k < probe_points.size(); ++k)
    f.probes.push_back({probe_points[k].x, probe_points[k].y, std::to_string(k + 1)});

  if (!highlighted_ids.empty()) {
    ParticleId max_id = 0;
    for (ParticleId id : p.id) max_id = std::max(max_id, id);
    std::vector<std::uint32_t> slot(static_cast<std::size_t>(max_id) + 1, std::numeric_limits<std::uint32_t>::max());
    for (std::size_t i = 0; i < n; ++i) slot[p.id[i]] = static_cast<std::uint32_t>(i);
    for (ParticleId id : highlighted_ids)
      if (id < slot.size() && slot[id] != std::numeric_limits<std::uint32_t>::max()) f.highlighted.push_back(slot[id]);
  }
  return f;
}

namespace {

class Writer {
 public:
  template <class T>
  void put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out_.append(b, sizeof(T));
  }
  void str(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size()));
    out_ += s;
  }
  void count(std::size_t n) { put(static_cast<std::uint32_t>(n)); }
  std::string take() { return std::move(out_); }
  void raw(const char* s, std::size_t n) { out_.append(s, n); }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& b, const std::string& what) : b_(b), what_(what) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = get<std::uint32_t>();
    need(n);
    std::string s = b_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  /// A count of items of at least `item_bytes` each; checked against what is left.
  std::size_t count(std::size_t item_bytes) {
    const auto n = get<std::uint32_t>();
    need(static_cast<std::size_t>(n) * item_bytes);
    return n;
  }
  void expect_magic() {
    need(kMagicSize);
    if (b_.compare(0, kMagicSize, kMagic) != 0) fail("not a wetsilo frame file (no WSFRAME1 header)");
    pos_ = kMagicSize;
  }
  void expect_end() const {
    if (pos_ != b_.size()) fail(fmt::format("{} bytes left over after the frame", b_.size() - pos_));
  }

 private:
  void need(std::size_t n) const {
    if (b_.size() - pos_ < n) fail("truncated");
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error(fmt::format("{}: malformed frame file: {}", what_, why));
  }
  const std::string& b_;
  const std::string& what_;
  std::size_t pos_ = 0;
};

}  // namespace

std::string encode_frame(const Frame& f) {
  Writer w;
  w.raw(kMagic, kMagicSize);
  w.put(f.time);
  w.str(f.phase);
  w.str(f.scalar_name);
  w.str(f.scalar_unit);
  w.count(f.particles.size());
  for (const FrameParticle& p : f.particles) {
    for (double v : {p.x, p.y, p.radius, p.vx, p.vy, p.omega, p.fx, p.fy, p.scalar}) w.put(v);
    w.put(static_cast<std::int32_t>(p.contact_count));
  }
  w.count(f.walls.size());
  for (const FrameWall& s : f.walls) {
    for (double v : {s.x1, s.y1, s.x2, s.y2}) w.put(v);
    w.put(static_cast<std::uint8_t>(s.is_gate));
    w.put(static_cast<std::uint8_t>(s.active));
  }
  w.count(f.contacts.size());
  for (const FrameContact& c : f.contacts) {
    w.put(c.i);
    w.put(c.j);
    w.put(c.normal_force);
    w.put(static_cast<std::uint8_t>(c.kind));
  }
  w.count(f.probes.size());
  for (const FrameProbe& p : f.probes) {
    w.put(p.x);
    w.put(p.y);
    w.str(p.label);
  }
  w.count(f.highlighted.size());
  for (std::uint32_t h : f.highlighted) w.put(h);
  w.put(static_cast<std::uint8_t>(f.outlet.has_value()));
  if (f.outlet) {
    w.put(f.outlet->x_left);
    w.put(f.outlet->x_right);
    w.put(f.outlet->y);
  }
  return w.take();
}

Frame decode_frame(const std::string& bytes, const std::string& what) {
  Reader r(bytes, what);
  r.expect_magic();
  Frame f;
  f.time = r.get<double>();
  f.phase = r.str();
  f.scalar_name = r.str();
  f.scalar_unit = r.str();
  f.particles.resize(r.count(9 * 8 + 4));
  for (FrameParticle& p : f.particles) {
    for (double* v : {&p.x, &p.y, &p.radius, &p.vx, &p.vy, &p.omega, &p.fx, &p.fy, &p.scalar}) *v = r.get<double>();
    p.contact_count = r.get<std::int32_t>();
  }
  f.walls.resize(r.count(4 * 8 + 2));
  for (FrameWall& s : f.walls) {
    for (double* v : {&s.x1, &s.y1, &s.x2, &s.y2}) *v = r.get<double>();
    s.is_gate = r.get<std::uint8_t>() != 0;
    s.active = r.get<std::uint8_t>() != 0;
  }
  f.contacts.resize(r.count(4 + 4 + 8 + 1));
  for (FrameContact& c : f.contacts) {
    c.i = r.get<std::uint32_t>();
    c.j = r.get<std::uint32_t>();
    c.normal_force = r.get<double>();
    const auto kind = r.get<std::uint8_t>();
    if (kind > 2) throw std::runtime_error(fmt::format("{}: malformed frame file: contact kind {}", what, kind));
    c.kind = static_cast<ContactKind>(kind);
  }
  f.probes.resize(r.count(8 + 8 + 4));
  for (FrameProbe& p : f.probes) {
    p.x = r.get<double>();
    p.y = r.get<double>();
    p.label = r.str();
  }
  f.highlighted.resize(r.count(4));
  for (std::uint32_t& h : f.highlighted) h = r.get<std::uint32_t>();
  if (r.get<std::uint8_t>() != 0) {
    FrameOutlet o;
    o.x_left = r.get<double>();
    o.x_right = r.get<double>();
    o.y = r.get<double>();
    f.outlet = o;
  }
  r.expect_end();
  return f;
}

void save_frame(const Frame& frame, const std::filesystem::path& path) {
  // Not write_file_atomic: a movie run saves hundreds of frames and an fsync
  // each would cost more than drawing them; the rename still keeps a reader
  // from seeing half a file.
  const std::string bytes = encode_frame(frame);
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot rename {} to {}: {}", tmp.string(), path.string(), ec.message()));
}

Frame load_frame(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return decode_frame(bytes, path.string());
}

}  // namespace wetsilo::io
