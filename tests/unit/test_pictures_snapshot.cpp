// Snapshot pictures: sizes, colours at known pixels, pHYs dpi, determinism.
#include <cairo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "../tools/demo_silo_frame.hpp"
#include "support/png.hpp"
#include "wetsilo/pictures/frame.hpp"
#include "wetsilo/pictures/snapshot.hpp"

namespace fs = std::filesystem;
using namespace wetsilo::io;
using wetsilo::testing::phys_ppm;
using wetsilo::testing::read_bytes;
using wetsilo::testing::read_png;

namespace {

/// Where pictures go: $WETSILO_PICTURES_DIR when set (to keep and look at
/// them), else a fresh folder under the test temp dir.
fs::path picture_dir(const std::string& name) {
  const char* keep = std::getenv("WETSILO_PICTURES_DIR");
  fs::path dir = keep ? fs::path(keep) : fs::path(::testing::TempDir()) / ("wetsilo_" + name);
  fs::create_directories(dir);
  return dir;
}

/// A 0.1 m box (left and right walls, a closed gate at the bottom) with one
/// particle of radius 10 mm at speed 1 m/s, one highlighted particle, and a probe.
Frame box_frame() {
  Frame f;
  f.time = 0.5;
  f.phase = "settling";
  f.walls = {{0.0, 0.0, 0.0, 0.1}, {0.1, 0.0, 0.1, 0.1}, {0.0, 0.0, 0.1, 0.0, true, true}};
  FrameParticle p;
  p.x = 0.05;
  p.y = 0.05;
  p.radius = 0.01;
  p.vx = 0.6;
  p.vy = 0.8;
  f.particles.push_back(p);
  FrameParticle q;
  q.x = 0.025;
  q.y = 0.08;
  q.radius = 0.005;
  f.particles.push_back(q);
  f.highlighted = {1};
  f.probes = {{0.1, 0.03, "1"}};
  return f;
}

SnapshotOptions box_options() {
  SnapshotOptions o;
  o.width_px = 400;
  o.height_px = 500;
  o.dpi = 100.0;
  o.color_by = ColorBy::speed;
  o.color_min = 0.0;
  o.color_max = 2.0;
  return o;
}

std::uint8_t to_byte(double c) { return static_cast<std::uint8_t>(std::lround(c * 255.0)); }

void expect_color(const Image& img, double x, double y, Rgb want, int tol, const char* what) {
  const auto p = img.at(static_cast<int>(std::floor(x)), static_cast<int>(std::floor(y)));
  EXPECT_NEAR(p.r, to_byte(want.r), tol) << what << " at (" << x << ", " << y << ")";
  EXPECT_NEAR(p.g, to_byte(want.g), tol) << what << " at (" << x << ", " << y << ")";
  EXPECT_NEAR(p.b, to_byte(want.b), tol) << what << " at (" << x << ", " << y << ")";
  EXPECT_EQ(p.a, 255) << what;
}

}  // namespace

TEST(PictureSnapshot, ViridisEndsAndMiddle) {
  EXPECT_NEAR(viridis(0.0).r, 0.267004, 1e-6);
  EXPECT_NEAR(viridis(1.0).g, 0.906157, 1e-6);
  EXPECT_NEAR(viridis(0.5).g, 0.566949, 1e-6);
  EXPECT_EQ(viridis(-3.0), viridis(0.0));
  EXPECT_EQ(viridis(7.0), viridis(1.0));
}

TEST(PictureSnapshot, KnownPixelsSizeAndDpi) {
  const Frame f = box_frame();
  const SnapshotOptions o = box_options();
  const fs::path png = picture_dir("snapshot") / "snapshot_box.png";
  render_snapshot(f, o, png);

  const wetsilo::testing::Png back = read_png(png);
  ASSERT_EQ(back.width, 400);
  ASSERT_EQ(back.height, 500);
  EXPECT_EQ(phys_ppm(read_bytes(png)), std::lround(100.0 / 0.0254));

  const ViewTransform t = make_view_transform(f, o);
  // The box fits the drawing area: 0.1 m spans most of the 400 px width.
  EXPECT_GT(t.scale * 0.1, 200.0);
  EXPECT_LT(t.scale * 0.1, 400.0);
  const Image& img = back.image;
  // Centre of the 1 m/s particle: viridis(1 / 2).
  expect_color(img, t.px(0.05), t.py(0.05), viridis(0.5), 2, "particle centre");
  // Middle of the left wall: the wall colour (dark grey).
  expect_color(img, t.px(0.0), t.py(0.06), Rgb{0.13, 0.13, 0.13}, 3, "left wall");
  // The active gate: dark brown.
  expect_color(img, t.px(0.07), t.py(0.0), Rgb{0.45, 0.22, 0.05}, 3, "gate");
  // Background corners and a point inside the silo away from everything.
  expect_color(img, 1, 1, Rgb{1, 1, 1}, 0, "top-left corner");
  expect_color(img, 398, 498, Rgb{1, 1, 1}, 0, "bottom-right corner");
  expect_color(img, t.px(0.08), t.py(0.08), Rgb{1, 1, 1}, 0, "empty silo");
  // The highlighted particle's red ring, just outside its radius.
  const double ring = 0.005 * t.scale + 0.5 * 1.2 * 100.0 / 72.0;
  const auto red = img.at(static_cast<int>(std::floor(t.px(0.025) + ring)),
                          static_cast<int>(std::floor(t.py(0.08))));
  EXPECT_GT(red.r, 180);
  EXPECT_LT(red.g, 90);
  EXPECT_LT(red.b, 90);
  // The probe marker sits on the right wall, drawn over it in red.
  expect_color(img, t.px(0.1), t.py(0.03), Rgb{0.85, 0.10, 0.10}, 3, "probe");
}

TEST(PictureSnapshot, SameFrameSameBytes) {
  const auto f = wetsilo::testing::demo_silo_frame(400);
  SnapshotOptions o;
  o.width_px = 300;
  o.height_px = 500;
  const auto dir = picture_dir("snapshot");
  render_snapshot(f, o, dir / "a.png");
  render_snapshot(f, o, dir / "b.png");
  const auto a = read_bytes(dir / "a.png");
  EXPECT_GT(a.size(), 1000U);
  EXPECT_EQ(a, read_bytes(dir / "b.png"));
  EXPECT_FALSE(fs::exists(dir / "a.png.tmp"));
}

TEST(PictureSnapshot, ColorBarFollowsTheRange) {
  // Two particles at the ends of the colour range get the map's two ends.
  Frame f = box_frame();
  f.particles[1].vx = 2.0;
  f.particles[1].radius = 0.01;
  f.particles[0].vx = f.particles[0].vy = 0.0;
  f.highlighted.clear();
  const SnapshotOptions o = box_options();
  const Image img = render_snapshot_image(f, o);
  const ViewTransform t = make_view_transform(f, o);
  expect_color(img, t.px(0.05), t.py(0.05), viridis(0.0), 2, "slow particle");
  expect_color(img, t.px(0.025), t.py(0.08), viridis(1.0), 2, "fast particle");
  EXPECT_EQ(color_range(f, o), (std::pair<double, double>{0.0, 2.0}));
}

TEST(PictureSnapshot, ForceChainWidthGrowsWithForce) {
  // Two horizontal chains, one 4x the force of the other: its line is wider.
  Frame f;
  f.walls = {{0.0, 0.0, 0.0, 0.1}, {0.1, 0.0, 0.1, 0.1}};
  for (double y : {0.03, 0.07}) {
    f.particles.push_back({0.02, y, 0.002});
    f.particles.push_back({0.08, y, 0.002});
  }
  f.contacts = {{0, 1, 1.0, ContactKind::contact}, {2, 3, 4.0, ContactKind::contact}};
  SnapshotOptions o = box_options();
  o.color_by = ColorBy::uniform;
  o.max_chain_width_pt = 8.0;
  const Image img = render_snapshot_image(f, o);
  const ViewTransform t = make_view_transform(f, o);
  auto dark_run = [&](double y_world) {
    const int x = static_cast<int>(t.px(0.05));
    int n = 0;
    for (int y = 0; y < img.height; ++y) {
      const auto p = img.at(x, y);
      if (p.r < 128 && std::abs(y - t.py(y_world)) < 20) ++n;
    }
    return n;
  };
  const int thin = dark_run(0.03);
  const int thick = dark_run(0.07);
  EXPECT_GE(thin, 1);
  EXPECT_GE(thick, 3 * thin);
}

TEST(PictureSnapshot, VectorFormatsAndBadInput) {
  const auto f = wetsilo::testing::demo_silo_frame(200);
  SnapshotOptions o;
  const auto dir = picture_dir("snapshot");
  render_snapshot(f, o, dir / "demo.svg");
  render_snapshot(f, o, dir / "demo.pdf");
  EXPECT_EQ(read_bytes(dir / "demo.svg").rfind("<?xml", 0), 0U);
  EXPECT_EQ(read_bytes(dir / "demo.pdf").rfind("%PDF", 0), 0U);
  EXPECT_THROW(render_snapshot(f, o, dir / "demo.bmp"), std::invalid_argument);
  o.width_px = 3;
  EXPECT_THROW(render_snapshot_image(f, o), std::invalid_argument);
  o.width_px = 800;
  o.dpi = 0.0;
  EXPECT_THROW(render_snapshot_image(f, o), std::invalid_argument);
  EXPECT_THROW(render_snapshot(f, SnapshotOptions{}, "/nonexistent_dir/x.png"), std::runtime_error);
}

TEST(PictureSnapshot, DemoSiloPictures) {
  // The example pictures a person looks at: the whole silo coloured by speed,
  // and the hopper zoomed in with force chains, bonds, bridges and probes.
  const auto f = wetsilo::testing::demo_silo_frame();
  const auto dir = picture_dir("snapshot");
  SnapshotOptions whole;
  whole.width_px = 800;
  whole.height_px = 1200;
  render_snapshot(f, whole, dir / "demo_silo_speed.png");
  SnapshotOptions zoom;
  zoom.width_px = 1200;
  zoom.height_px = 900;
  zoom.view = ViewBox{-0.07, -0.005, 0.07, 0.075};
  zoom.color_by = ColorBy::uniform;  // grey particles, black force chains (Fig. 5)
  render_snapshot(f, zoom, dir / "demo_silo_chains.png");
  SnapshotOptions bridges = zoom;
  bridges.color_by = ColorBy::scalar;
  bridges.draw_contacts = false;
  render_snapshot(f, bridges, dir / "demo_silo_bridges.png");
  for (const char* name :
       {"demo_silo_speed.png", "demo_silo_chains.png", "demo_silo_bridges.png"}) {
    EXPECT_GT(fs::file_size(dir / name), 10000U) << name;
  }
}
