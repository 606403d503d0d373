// VTK files read back by a real VTK 9 reader (tests/tools/read_vtk.py, which
// needs python3-vtk9): positions, radii, arrays, cells and the .pvd collection.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "../tools/demo_silo_frame.hpp"
#include "support/media.hpp"
#include "wetsilo/pictures/vtk.hpp"

namespace fs = std::filesystem;
using namespace wetsilo::io;
using nlohmann::json;
using wetsilo::testing::have_python_vtk;
using wetsilo::testing::read_with_vtk;

namespace {

fs::path out_dir() {
  fs::path dir = fs::path(::testing::TempDir()) / "wetsilo_vtk";
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST(PictureVtk, ParticlesReadBackWithVtk) {
  if (!have_python_vtk()) GTEST_SKIP() << "python3-vtk9 is not installed";
  Frame f = wetsilo::testing::demo_silo_frame(300);
  f.particles[7].x = 0.1 + 1e-17;  // digits that only a round-trip format keeps
  f.particles[7].radius = 1.0 / 3.0 * 1e-3;
  const fs::path file = out_dir() / "particles.vtp";
  write_vtp_particles(file, f);
  const json d = read_with_vtk(file);
  ASSERT_FALSE(d.is_null());
  ASSERT_EQ(d["n_points"].get<std::size_t>(), f.particles.size());
  EXPECT_EQ(d["n_cells"].get<std::size_t>(), f.particles.size());  // one vertex each
  const auto& pd = d["point_data"];
  for (const char* name : {"radius", "velocity", "angular_velocity", "force", "contact_count",
                           "highlighted", "bridges"}) {
    EXPECT_TRUE(pd.contains(name)) << name;
  }
  for (std::size_t i = 0; i < f.particles.size(); ++i) {
    const auto& p = f.particles[i];
    EXPECT_EQ(d["points"][i][0].get<double>(), p.x) << i;
    EXPECT_EQ(d["points"][i][1].get<double>(), p.y) << i;
    EXPECT_EQ(d["points"][i][2].get<double>(), 0.0) << i;
    EXPECT_EQ(pd["radius"][i].get<double>(), p.radius) << i;
    EXPECT_EQ(pd["velocity"][i][1].get<double>(), p.vy) << i;
    EXPECT_EQ(pd["angular_velocity"][i][2].get<double>(), p.omega) << i;
    EXPECT_EQ(pd["force"][i][0].get<double>(), p.fx) << i;
    EXPECT_EQ(pd["contact_count"][i].get<int>(), p.contact_count) << i;
    EXPECT_EQ(pd["bridges"][i].get<double>(), p.scalar) << i;
  }
  EXPECT_EQ(pd["highlighted"][f.highlighted.front()].get<int>(), 1);
  EXPECT_EQ(d["field_data"]["TimeValue"][0].get<double>(), f.time);
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
}

TEST(PictureVtk, WallsAndContactsReadBackWithVtk) {
  if (!have_python_vtk()) GTEST_SKIP() << "python3-vtk9 is not installed";
  const Frame f = wetsilo::testing::demo_silo_frame(200);
  const fs::path walls = out_dir() / "walls.vtp";
  const fs::path contacts = out_dir() / "contacts.vtp";
  write_vtp_walls(walls, f);
  write_vtp_contacts(contacts, f);

  const json w = read_with_vtk(walls);
  ASSERT_FALSE(w.is_null());
  ASSERT_EQ(w["n_cells"].get<std::size_t>(), f.walls.size());
  for (std::size_t k = 0; k < f.walls.size(); ++k) {
    const auto ids = w["cells"][k];
    ASSERT_EQ(ids.size(), 2U);
    EXPECT_EQ(w["points"][ids[0].get<int>()][0].get<double>(), f.walls[k].x1);
    EXPECT_EQ(w["points"][ids[1].get<int>()][1].get<double>(), f.walls[k].y2);
    EXPECT_EQ(w["cell_data"]["is_gate"][k].get<int>(), f.walls[k].is_gate ? 1 : 0);
    EXPECT_EQ(w["cell_data"]["active"][k].get<int>(), f.walls[k].active ? 1 : 0);
  }

  const json c = read_with_vtk(contacts);
  ASSERT_FALSE(c.is_null());
  ASSERT_EQ(c["n_cells"].get<std::size_t>(), f.contacts.size());
  ASSERT_GT(f.contacts.size(), 100U);
  for (std::size_t k = 0; k < f.contacts.size(); ++k) {
    const auto ids = c["cells"][k];
    EXPECT_EQ(ids[0].get<std::uint32_t>(), f.contacts[k].i);
    EXPECT_EQ(ids[1].get<std::uint32_t>(), f.contacts[k].j);
    EXPECT_EQ(c["cell_data"]["normal_force"][k].get<double>(), f.contacts[k].normal_force);
    EXPECT_EQ(c["cell_data"]["kind"][k].get<int>(), static_cast<int>(f.contacts[k].kind));
  }
  Frame bad = f;
  bad.contacts.push_back({0, 100000, 1.0, ContactKind::contact});
  EXPECT_THROW(write_vtp_contacts(out_dir() / "bad.vtp", bad), std::invalid_argument);
}

TEST(PictureVtk, PvdCollectionReadsEveryStep) {
  if (!have_python_vtk()) GTEST_SKIP() << "python3-vtk9 is not installed";
  const fs::path dir = out_dir() / "series";
  fs::create_directories(dir);
  PvdWriter pvd(dir / "run.pvd");
  Frame f = wetsilo::testing::demo_silo_frame(50);
  for (int step = 0; step < 3; ++step) {
    f.time = 0.1 * step;
    f.particles.resize(50 - static_cast<std::size_t>(step) * 10);  // particles leave
    f.contacts.clear();
    const std::string name = "particles_" + std::to_string(step) + ".vtp";
    write_vtp_particles(dir / name, f);
    write_vtp_walls(dir / ("walls_" + std::to_string(step) + ".vtp"), f);
    pvd.add(f.time, name, 0);
    pvd.add(f.time, "walls_" + std::to_string(step) + ".vtp", 1);
    pvd.write();  // valid after every step
  }
  EXPECT_EQ(pvd.size(), 6U);
  EXPECT_FALSE(fs::exists(dir / "run.pvd.tmp"));
  const json d = read_with_vtk(dir / "run.pvd");
  ASSERT_FALSE(d.is_null());
  ASSERT_EQ(d["datasets"].size(), 6U);
  for (int step = 0; step < 3; ++step) {
    const auto& ds = d["datasets"][2 * step];
    EXPECT_DOUBLE_EQ(ds["timestep"].get<double>(), 0.1 * step);
    EXPECT_EQ(ds["part"].get<int>(), 0);
    EXPECT_EQ(ds["n_points"].get<int>(), 50 - step * 10);
    EXPECT_EQ(d["datasets"][2 * step + 1]["part"].get<int>(), 1);
  }
}

TEST(PictureVtk, UnwritablePathThrows) {
  const Frame f = wetsilo::testing::demo_silo_frame(10);
  EXPECT_THROW(write_vtp_particles("/nonexistent_dir/p.vtp", f), std::runtime_error);
  PvdWriter pvd("/nonexistent_dir/run.pvd");
  pvd.add(0.0, "p.vtp");
  EXPECT_THROW(pvd.write(), std::runtime_error);
}
