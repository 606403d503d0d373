#include "wetsilo/pictures/snapshot.hpp"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "wetsilo/pictures/cairo_draw.hpp"
#include "wetsilo/pictures/plot.hpp"

namespace wetsilo::io {

static_assert(std::endian::native == std::endian::little,
              "Image::bgra assumes cairo's ARGB32 is stored as B,G,R,A bytes");

namespace {

// matplotlib's viridis at t = 0, 1/16, ..., 1.
constexpr std::array<std::array<double, 3>, 17> viridis_knots{{
    {0.267004, 0.004874, 0.329415}, {0.282327, 0.094955, 0.417331},
    {0.278826, 0.175490, 0.483397}, {0.258965, 0.251537, 0.524736},
    {0.229739, 0.322361, 0.545706}, {0.199430, 0.387607, 0.554642},
    {0.172719, 0.448791, 0.557885}, {0.149039, 0.508051, 0.557250},
    {0.127568, 0.566949, 0.550556}, {0.120638, 0.625828, 0.533488},
    {0.157851, 0.683765, 0.501686}, {0.246070, 0.738910, 0.452024},
    {0.369214, 0.788888, 0.382914}, {0.515992, 0.831158, 0.294279},
    {0.678489, 0.863742, 0.189503}, {0.845561, 0.887322, 0.099702},
    {0.993248, 0.906157, 0.143936},
}};

constexpr Rgb wall_color{0.13, 0.13, 0.13};
constexpr Rgb gate_color{0.45, 0.22, 0.05};
constexpr Rgb inactive_gate_color{0.65, 0.65, 0.65};
constexpr Rgb chain_color{0.05, 0.05, 0.05};
constexpr Rgb bond_color{0.10, 0.35, 0.85};
constexpr Rgb bridge_color{0.95, 0.50, 0.05};
constexpr Rgb highlight_color{0.90, 0.05, 0.05};
constexpr Rgb probe_color{0.85, 0.10, 0.10};

double pt_to_px(double pt, const SnapshotOptions& o) { return pt * o.dpi / 72.0; }

struct Layout {
  double x0, y0, x1, y1;  // drawing area [px]
  double font_px;
  double colorbar_x;  // left edge of the colour bar
  double bottom_y;    // baseline band for the scale bar
};

bool wants_colorbar(const SnapshotOptions& o) {
  return o.draw_colorbar && o.color_by != ColorBy::uniform;
}

Layout make_layout(const Frame& frame, const SnapshotOptions& o) {
  Layout l{};
  l.font_px = pt_to_px(o.font_pt, o);
  const double m = pt_to_px(o.margin_pt, o);
  l.x0 = m;
  l.y0 = m + (o.draw_text ? 1.8 * l.font_px : 0.0);
  l.x1 = o.width_px - m;
  l.y1 = o.height_px - m - (o.draw_scale_bar || o.draw_contacts ? 2.4 * l.font_px : 0.0);
  if (wants_colorbar(o)) {
    l.x1 -= 7.5 * l.font_px;
  }
  l.colorbar_x = l.x1 + 1.5 * l.font_px;
  if (o.draw_probes && !frame.probes.empty()) {
    l.x1 -= 2.0 * l.font_px;  // room for the labels right of the probes
  }
  l.bottom_y = o.height_px - m;
  if (l.x1 <= l.x0 + 1.0 || l.y1 <= l.y0 + 1.0) {
    throw std::invalid_argument(fmt::format(
        "snapshot: width_px {} x height_px {} leaves no drawing area with margin_pt {} and "
        "font_pt {} at dpi {}",
        o.width_px, o.height_px, o.margin_pt, o.font_pt, o.dpi));
  }
  return l;
}

ViewBox default_view(const Frame& frame) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  ViewBox v{inf, inf, -inf, -inf};
  auto grow = [&v](double x, double y, double r) {
    v.x_min = std::min(v.x_min, x - r);
    v.y_min = std::min(v.y_min, y - r);
    v.x_max = std::max(v.x_max, x + r);
    v.y_max = std::max(v.y_max, y + r);
  };
  for (const auto& w : frame.walls) {
    grow(w.x1, w.y1, 0.0);
    grow(w.x2, w.y2, 0.0);
  }
  if (frame.walls.empty()) {
    for (const auto& p : frame.particles) grow(p.x, p.y, p.radius);
  }
  if (!(v.x_max > v.x_min)) {  // empty or degenerate: a unit box around what there is
    const double cx = std::isfinite(v.x_min) ? 0.5 * (v.x_min + v.x_max) : 0.0;
    v.x_min = cx - 0.5;
    v.x_max = cx + 0.5;
  }
  if (!(v.y_max > v.y_min)) {
    const double cy = std::isfinite(v.y_min) ? 0.5 * (v.y_min + v.y_max) : 0.0;
    v.y_min = cy - 0.5;
    v.y_max = cy + 0.5;
  }
  return v;
}

ViewTransform transform_for(const Frame& frame, const SnapshotOptions& o, const Layout& l) {
  const ViewBox v = o.view.value_or(default_view(frame));
  const double vw = v.x_max - v.x_min;
  const double vh = v.y_max - v.y_min;
  if (!(vw > 0.0) || !(vh > 0.0)) {
    throw std::invalid_argument("snapshot: view box must have x_max > x_min and y_max > y_min");
  }
  ViewTransform t;
  t.scale = std::min((l.x1 - l.x0) / vw, (l.y1 - l.y0) / vh);
  const double cx = 0.5 * (l.x0 + l.x1);
  const double cy = 0.5 * (l.y0 + l.y1);
  t.offset_x = cx - t.scale * 0.5 * (v.x_min + v.x_max);
  t.offset_y = cy + t.scale * 0.5 * (v.y_min + v.y_max);
  return t;
}

std::string colorbar_label(const Frame& frame, ColorBy by) {
  switch (by) {
    case ColorBy::speed: return "speed [m/s]";
    case ColorBy::radius: return "radius [mm]";
    case ColorBy::scalar: {
      std::string s = frame.scalar_name.empty() ? std::string("value") : frame.scalar_name;
      if (!frame.scalar_unit.empty()) s += " [" + frame.scalar_unit + "]";
      return s;
    }
    case ColorBy::uniform: break;
  }
  return {};
}

double max_force(const Frame& frame) {
  double f = 0.0;
  for (const auto& c : frame.contacts) f = std::max(f, std::abs(c.normal_force));
  return f;
}

void draw_particles(cairo_t* cr, const Frame& frame, const SnapshotOptions& o,
                    const ViewTransform& t) {
  const auto [lo, hi] = color_range(frame, o);
  for (const auto& p : frame.particles) {
    const Rgb c = o.color_by == ColorBy::uniform
                      ? o.uniform_color
                      : viridis((color_value(p, o.color_by) - lo) / (hi - lo));
    const double r = std::max(p.radius * t.scale, 0.5);
    cairo_new_path(cr);
    cairo_arc(cr, t.px(p.x), t.py(p.y), r, 0.0, 2.0 * std::numbers::pi);
    set_color(cr, c, o.particle_opacity);
    if (r >= 4.0) {
      cairo_fill_preserve(cr);
      set_color(cr, Rgb{0.6 * c.r, 0.6 * c.g, 0.6 * c.b}, o.particle_opacity);
      cairo_set_line_width(cr, std::min(1.0, 0.08 * r));
      cairo_stroke(cr);
    } else {
      cairo_fill(cr);
    }
  }
}

void draw_contacts(cairo_t* cr, const Frame& frame, const SnapshotOptions& o,
                   const ViewTransform& t) {
  const double fmax = o.force_max.value_or(max_force(frame));
  const double wmax = pt_to_px(o.max_chain_width_pt, o);
  const auto n = frame.particles.size();
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  // Bridges first, then bonds, then the compressive chains on top.
  for (ContactKind kind : {ContactKind::bridge, ContactKind::bond, ContactKind::contact}) {
    if (kind == ContactKind::bridge && !o.draw_bridges) continue;
    if (kind == ContactKind::bond && !o.draw_bonds) continue;
    const Rgb color = kind == ContactKind::contact ? chain_color
                      : kind == ContactKind::bond  ? bond_color
                                                   : bridge_color;
    set_color(cr, color);
    for (const auto& c : frame.contacts) {
      if (c.kind != kind || c.i >= n || c.j >= n) continue;
      const double f = std::abs(c.normal_force);
      double w = fmax > 0.0 ? wmax * f / fmax : 0.0;
      if (kind == ContactKind::contact) {
        if (fmax <= 0.0 || f < o.min_force_fraction * fmax) continue;
      } else {
        w = std::max(w, 0.6);  // capillary forces are small: keep them visible
      }
      const auto& a = frame.particles[c.i];
      const auto& b = frame.particles[c.j];
      cairo_set_line_width(cr, std::max(w, 0.3));
      cairo_move_to(cr, t.px(a.x), t.py(a.y));
      cairo_line_to(cr, t.px(b.x), t.py(b.y));
      cairo_stroke(cr);
    }
  }
}

void draw_highlight(cairo_t* cr, const Frame& frame, const SnapshotOptions& o,
                    const ViewTransform& t) {
  set_color(cr, highlight_color);
  cairo_set_line_width(cr, pt_to_px(1.2, o));
  for (auto idx : frame.highlighted) {
    if (idx >= frame.particles.size()) continue;
    const auto& p = frame.particles[idx];
    cairo_new_path(cr);
    cairo_arc(cr, t.px(p.x), t.py(p.y), p.radius * t.scale + 0.5 * pt_to_px(1.2, o), 0.0,
              2.0 * std::numbers::pi);
    cairo_stroke(cr);
  }
}

void draw_walls(cairo_t* cr, const Frame& frame, const SnapshotOptions& o, const ViewTransform& t) {
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (const auto& w : frame.walls) {
    if (w.is_gate && !w.active) {
      if (!o.draw_inactive_gate) continue;
      const double dash = pt_to_px(2.0, o);
      cairo_set_dash(cr, &dash, 1, 0.0);
      cairo_set_line_width(cr, pt_to_px(0.6, o));
      set_color(cr, inactive_gate_color);
    } else {
      cairo_set_dash(cr, nullptr, 0, 0.0);
      cairo_set_line_width(cr, pt_to_px(o.wall_width_pt, o));
      set_color(cr, w.is_gate ? gate_color : wall_color);
    }
    cairo_move_to(cr, t.px(w.x1), t.py(w.y1));
    cairo_line_to(cr, t.px(w.x2), t.py(w.y2));
    cairo_stroke(cr);
  }
  cairo_set_dash(cr, nullptr, 0, 0.0);
}

void draw_outlet(cairo_t* cr, const Frame& frame, const SnapshotOptions& o, const ViewTransform& t) {
  if (!frame.outlet) return;
  const auto& out = *frame.outlet;
  const double dash = pt_to_px(1.5, o);
  set_color(cr, highlight_color, 0.8);
  cairo_set_line_width(cr, pt_to_px(0.8, o));
  cairo_set_dash(cr, &dash, 1, 0.0);
  cairo_move_to(cr, t.px(out.x_left), t.py(out.y));
  cairo_line_to(cr, t.px(out.x_right), t.py(out.y));
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0.0);
}

void draw_probes(cairo_t* cr, const Frame& frame, const SnapshotOptions& o, const ViewTransform& t,
                 const Layout& l) {
  const double r = 0.32 * l.font_px;
  cairo_set_font_size(cr, 0.85 * l.font_px);
  for (const auto& p : frame.probes) {
    const double x = t.px(p.x);
    const double y = t.py(p.y);
    cairo_new_path(cr);
    cairo_arc(cr, x, y, r, 0.0, 2.0 * std::numbers::pi);
    set_color(cr, probe_color);
    cairo_fill_preserve(cr);
    set_color(cr, Rgb{1, 1, 1});
    cairo_set_line_width(cr, pt_to_px(0.5, o));
    cairo_stroke(cr);
    set_color(cr, probe_color);
    draw_text(cr, x + r + 0.35 * l.font_px + 0.5 * pt_to_px(o.wall_width_pt, o), y, p.label, 0.0,
              0.5);
  }
}

/// Returns the right end of the bar's label [px].
double draw_scale_bar(cairo_t* cr, const SnapshotOptions& o, const ViewTransform& t,
                      const Layout& l) {
  const double len = o.scale_bar_length * t.scale;
  const double x = l.x0;
  const double y = l.bottom_y - 0.4 * l.font_px;
  const double tick = 0.4 * l.font_px;
  set_color(cr, wall_color);
  cairo_set_line_width(cr, pt_to_px(1.2, o));
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  cairo_move_to(cr, x, y);
  cairo_line_to(cr, x + len, y);
  cairo_move_to(cr, x, y - tick);
  cairo_line_to(cr, x, y + tick * 0.5);
  cairo_move_to(cr, x + len, y - tick);
  cairo_line_to(cr, x + len, y + tick * 0.5);
  cairo_stroke(cr);
  const double L = o.scale_bar_length;
  const std::string label = L < 1.0 ? fmt::format("{:g} mm", L * 1e3) : fmt::format("{:g} m", L);
  cairo_set_font_size(cr, l.font_px);
  draw_text(cr, x + len + 0.5 * l.font_px, y, label, 0.0, 0.5);
  return x + len + 0.5 * l.font_px + text_advance(cr, label);
}

/// A small key of the line kinds present, bottom right; left out when it
/// would reach left of `min_x` (the scale bar) in a small picture.
void draw_chain_key(cairo_t* cr, const Frame& frame, const SnapshotOptions& o, const Layout& l,
                    double min_x) {
  bool has[3] = {false, false, false};
  for (const auto& c : frame.contacts) has[static_cast<int>(c.kind)] = true;
  if (!o.draw_bonds) has[1] = false;
  if (!o.draw_bridges) has[2] = false;
  const char* names[3] = {"contact force", "bond", "liquid bridge"};
  const Rgb colors[3] = {chain_color, bond_color, bridge_color};
  cairo_set_font_size(cr, 0.85 * l.font_px);
  double x = o.width_px - pt_to_px(o.margin_pt, o);
  double width = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (has[k]) width += text_advance(cr, names[k]) + 3.0 * l.font_px;
  }
  if (x - width < min_x + l.font_px) return;
  const double y = l.bottom_y - 0.4 * l.font_px;
  for (int k = 2; k >= 0; --k) {
    if (!has[k]) continue;
    cairo_text_extents_t e;
    cairo_text_extents(cr, names[k], &e);
    set_color(cr, wall_color);
    draw_text(cr, x, y, names[k], 1.0, 0.5);
    x -= e.x_advance + 0.4 * l.font_px;
    set_color(cr, colors[k]);
    cairo_set_line_width(cr, pt_to_px(1.5, o));
    cairo_move_to(cr, x - 1.6 * l.font_px, y);
    cairo_line_to(cr, x, y);
    cairo_stroke(cr);
    x -= 1.6 * l.font_px + 1.0 * l.font_px;
  }
}

void draw_colorbar(cairo_t* cr, const Frame& frame, const SnapshotOptions& o, const Layout& l) {
  const auto [lo, hi] = color_range(frame, o);
  const double bw = 1.1 * l.font_px;
  const double x = l.colorbar_x;
  const double y_top = l.y0 + 0.5 * l.font_px;
  const double h = std::max(0.4 * (l.y1 - l.y0), 4.0 * l.font_px);
  const double y_bot = y_top + h;
  auto* pattern = cairo_pattern_create_linear(0.0, y_bot, 0.0, y_top);
  for (std::size_t k = 0; k < viridis_knots.size(); ++k) {
    const auto& c = viridis_knots[k];
    cairo_pattern_add_color_stop_rgb(pattern, static_cast<double>(k) / 16.0, c[0], c[1], c[2]);
  }
  cairo_rectangle(cr, x, y_top, bw, h);
  cairo_set_source(cr, pattern);
  cairo_fill(cr);
  cairo_pattern_destroy(pattern);
  set_color(cr, wall_color);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, x, y_top, bw, h);
  cairo_stroke(cr);

  cairo_set_font_size(cr, 0.85 * l.font_px);
  const auto ticks = nice_ticks(lo, hi, 5);
  double max_label_w = 0.0;
  for (double v : ticks) {
    const double y = y_bot - (v - lo) / (hi - lo) * h;
    cairo_move_to(cr, x + bw, y);
    cairo_line_to(cr, x + bw + 0.35 * l.font_px, y);
    cairo_stroke(cr);
    const std::string s = format_tick(v, ticks);
    cairo_text_extents_t e;
    cairo_text_extents(cr, s.c_str(), &e);
    max_label_w = std::max(max_label_w, e.width);
    draw_text(cr, x + bw + 0.55 * l.font_px, y, s, 0.0, 0.5);
  }
  cairo_save(cr);
  cairo_translate(cr, x + bw + 0.9 * l.font_px + max_label_w, y_top + 0.5 * h);
  cairo_rotate(cr, std::numbers::pi / 2.0);
  cairo_set_font_size(cr, l.font_px);
  draw_text(cr, 0.0, 0.0, colorbar_label(frame, o.color_by), 0.5, 1.0);
  cairo_restore(cr);
}

void draw_caption(cairo_t* cr, const Frame& frame, const SnapshotOptions& o) {
  const double f = pt_to_px(o.font_pt, o);
  const double m = pt_to_px(o.margin_pt, o);
  std::string s = fmt::format("t = {:.4f} s", frame.time);
  if (!frame.phase.empty()) s += "   " + frame.phase;
  if (!o.title.empty()) s += "   " + o.title;
  cairo_set_font_size(cr, f);
  set_color(cr, wall_color);
  draw_text(cr, m, m, s, 0.0, 0.0);
}

/// Draws the whole picture on `cr` in pixel units.
void draw_snapshot(cairo_t* cr, const Frame& frame, const SnapshotOptions& o) {
  const Layout l = make_layout(frame, o);
  const ViewTransform t = transform_for(frame, o, l);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
  cairo_paint(cr);
  // The world is clipped to the drawing area (a zoomed view must not draw
  // over the text or the colour bar), widened so that the walls' thickness
  // at the edges of the default view is kept.
  const double pad = 0.5 * pt_to_px(o.wall_width_pt, o) + 1.0;
  cairo_save(cr);
  cairo_rectangle(cr, l.x0 - pad, l.y0 - pad, l.x1 - l.x0 + 2.0 * pad, l.y1 - l.y0 + 2.0 * pad);
  cairo_clip(cr);
  draw_particles(cr, frame, o, t);
  if (o.draw_contacts) draw_contacts(cr, frame, o, t);
  if (o.draw_highlight) draw_highlight(cr, frame, o, t);
  if (o.draw_walls) draw_walls(cr, frame, o, t);
  if (o.draw_outlet) draw_outlet(cr, frame, o, t);
  cairo_restore(cr);
  if (o.draw_probes) draw_probes(cr, frame, o, t, l);
  const double scale_bar_end = o.draw_scale_bar ? draw_scale_bar(cr, o, t, l) : l.x0;
  if (o.draw_contacts && !frame.contacts.empty()) {
    draw_chain_key(cr, frame, o, l, scale_bar_end);
  }
  if (wants_colorbar(o)) draw_colorbar(cr, frame, o, l);
  if (o.draw_text) draw_caption(cr, frame, o);
}

void check_options(const SnapshotOptions& o) {
  if (o.width_px < 16 || o.height_px < 16 || o.width_px > 16384 || o.height_px > 16384) {
    throw std::invalid_argument(fmt::format(
        "snapshot: width_px = {}, height_px = {}: each must be in [16, 16384]", o.width_px,
        o.height_px));
  }
  if (!(o.dpi > 0.0) || !std::isfinite(o.dpi)) {
    throw std::invalid_argument(fmt::format("snapshot: dpi = {} must be > 0", o.dpi));
  }
}

// PNG chunk CRC (ISO 3309 / PNG spec §5.5).
std::uint32_t crc32(const unsigned char* data, std::size_t n) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFU;
  for (std::size_t i = 0; i < n; ++i) c = table[(c ^ data[i]) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}

void put_be32(std::string& s, std::uint32_t v) {
  s.push_back(static_cast<char>((v >> 24) & 0xFFU));
  s.push_back(static_cast<char>((v >> 16) & 0xFFU));
  s.push_back(static_cast<char>((v >> 8) & 0xFFU));
  s.push_back(static_cast<char>(v & 0xFFU));
}

/// The pHYs chunk (pixels per metre, unit = metre) for `dpi`.
std::string phys_chunk(double dpi) {
  const auto ppm = static_cast<std::uint32_t>(std::lround(dpi / 0.0254));
  std::string body = "pHYs";
  put_be32(body, ppm);
  put_be32(body, ppm);
  body.push_back('\x01');
  std::string chunk;
  put_be32(chunk, 9);
  chunk += body;
  put_be32(chunk, crc32(reinterpret_cast<const unsigned char*>(body.data()), body.size()));
  return chunk;
}

cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

void write_file_atomically(const std::filesystem::path& path, const std::string& bytes) {
  auto tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot open " + tmp.string() + " for writing");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string());
}

}  // namespace

Rgb viridis(double t) {
  if (!(t > 0.0)) t = 0.0;  // also maps NaN to the low end
  if (t > 1.0) t = 1.0;
  const double s = t * 16.0;
  const auto k = std::min(static_cast<std::size_t>(s), std::size_t{15});
  const double f = s - static_cast<double>(k);
  const auto& a = viridis_knots[k];
  const auto& b = viridis_knots[k + 1];
  return {a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])};
}

Image::Pixel Image::at(int px, int py) const {
  if (px < 0 || py < 0 || px >= width || py >= height) {
    throw std::out_of_range(fmt::format("Image::at({}, {}) outside {}x{}", px, py, width, height));
  }
  const auto i = (static_cast<std::size_t>(py) * static_cast<std::size_t>(width) +
                  static_cast<std::size_t>(px)) * 4;
  return {bgra[i + 2], bgra[i + 1], bgra[i], bgra[i + 3]};
}

void write_png(const Image& image, const std::filesystem::path& path, double dpi) {
  SurfacePtr surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, image.width, image.height),
      cairo_surface_destroy);
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("write_png: cannot create a cairo surface");
  }
  cairo_surface_flush(surface.get());
  unsigned char* dst = cairo_image_surface_get_data(surface.get());
  const auto stride = static_cast<std::size_t>(cairo_image_surface_get_stride(surface.get()));
  const auto row = static_cast<std::size_t>(image.width) * 4;
  for (int y = 0; y < image.height; ++y) {
    std::memcpy(dst + static_cast<std::size_t>(y) * stride,
                image.bgra.data() + static_cast<std::size_t>(y) * row, row);
  }
  cairo_surface_mark_dirty(surface.get());
  std::string png;
  if (cairo_surface_write_to_png_stream(surface.get(), append_to_string, &png) !=
      CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("write_png: cairo failed to encode " + path.string());
  }
  // IHDR is the first chunk: 8-byte signature + 4 length + 4 type + 13 data + 4 CRC.
  constexpr std::size_t after_ihdr = 33;
  if (png.size() < after_ihdr || png.compare(12, 4, "IHDR") != 0) {
    throw std::runtime_error("write_png: unexpected PNG layout from cairo");
  }
  png.insert(after_ihdr, phys_chunk(dpi));
  write_file_atomically(path, png);
}

double color_value(const FrameParticle& p, ColorBy by) {
  switch (by) {
    case ColorBy::speed: return std::hypot(p.vx, p.vy);
    case ColorBy::radius: return p.radius * 1e3;
    case ColorBy::scalar: return p.scalar;
    case ColorBy::uniform: return 0.0;
  }
  return 0.0;
}

std::pair<double, double> color_range(const Frame& frame, const SnapshotOptions& o) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const auto& p : frame.particles) {
    const double v = color_value(p, o.color_by);
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!std::isfinite(lo)) {
    lo = 0.0;
    hi = 1.0;
  }
  if (o.color_by == ColorBy::speed) lo = 0.0;
  lo = o.color_min.value_or(lo);
  hi = o.color_max.value_or(hi);
  if (!(hi > lo)) {  // one value: centre it in a range of width 1 (or 10 % of it)
    const double half = lo == 0.0 ? 0.5 : 0.05 * std::abs(lo);
    hi = lo + half;
    lo = lo - half;
    if (o.color_by == ColorBy::speed && lo < 0.0) {
      hi -= lo;
      lo = 0.0;
    }
  }
  return {lo, hi};
}

ViewTransform make_view_transform(const Frame& frame, const SnapshotOptions& options) {
  check_options(options);
  return transform_for(frame, options, make_layout(frame, options));
}

Image render_snapshot_image(const Frame& frame, const SnapshotOptions& options) {
  check_options(options);
  return draw_image(options.width_px, options.height_px, "snapshot",
                    [&](cairo_t* cr) { draw_snapshot(cr, frame, options); });
}

void render_snapshot(const Frame& frame, const SnapshotOptions& options,
                     const std::filesystem::path& path) {
  const auto ext = path.extension().string();
  if (ext == ".png") {
    write_png(render_snapshot_image(frame, options), path, options.dpi);
    return;
  }
  if (ext != ".svg" && ext != ".pdf") {
    throw std::invalid_argument("render_snapshot: " + path.string() +
                                ": extension must be .png, .svg or .pdf");
  }
  check_options(options);
  const double k = 72.0 / options.dpi;  // pixels -> points
  const double w = options.width_px * k;
  const double h = options.height_px * k;
  auto tmp = path;
  tmp += ".tmp";
  {
    SurfacePtr surface(ext == ".svg" ? cairo_svg_surface_create(tmp.c_str(), w, h)
                                     : cairo_pdf_surface_create(tmp.c_str(), w, h),
                       cairo_surface_destroy);
    if (ext == ".pdf") {  // cairo stamps the current time otherwise
      cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_CREATE_DATE,
                                     "2000-01-01T00:00:00Z");
    }
    CairoPtr cr(cairo_create(surface.get()), cairo_destroy);
    cairo_scale(cr.get(), k, k);
    draw_snapshot(cr.get(), frame, options);
    cairo_surface_finish(surface.get());
    if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
      throw std::runtime_error("render_snapshot: cannot write " + path.string() + ": " +
                               cairo_status_to_string(cairo_surface_status(surface.get())));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("render_snapshot: cannot rename " + tmp.string());
}

}  // namespace wetsilo::io
