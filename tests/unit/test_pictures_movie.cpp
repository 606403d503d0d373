// Movies through ffmpeg: frame counts by ffprobe, odd sizes, GIF, errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "../tools/demo_silo_frame.hpp"
#include "support/media.hpp"
#include "wetsilo/pictures/movie.hpp"

namespace fs = std::filesystem;
using namespace wetsilo::io;
using wetsilo::testing::have_ffmpeg;

namespace {

fs::path out_dir() {
  fs::path dir = fs::path(::testing::TempDir()) / "wetsilo_movie";
  fs::create_directories(dir);
  return dir;
}

void write_demo_movie(const fs::path& path, int frames, int w, int h, int scale_width_px = 0) {
  SnapshotOptions o;
  o.width_px = w;
  o.height_px = h;
  o.dpi = 60.0;
  MovieOptions mo{10.0};
  mo.scale_width_px = scale_width_px;
  MovieWriter movie(path, w, h, mo);
  auto f = wetsilo::testing::demo_silo_frame(300);
  for (int k = 0; k < frames; ++k) {
    f.time = 0.01 * k;
    for (auto& p : f.particles) p.y -= 0.0005;  // something moves
    movie.add_frame(f, o);
  }
  EXPECT_EQ(movie.frame_count(), frames);
  movie.close();
}

}  // namespace

TEST(PictureMovie, Mp4HasEveryFrame) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const fs::path path = out_dir() / "demo.mp4";
  write_demo_movie(path, 7, 160, 240);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path.string() + ".part"));
  EXPECT_FALSE(fs::exists(path.string() + ".ffmpeg.log"));
  EXPECT_EQ(wetsilo::testing::ffprobe_video(path), "160,240,7");
}

TEST(PictureMovie, OddSizeIsPaddedAndGifWorks) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const fs::path mp4 = out_dir() / "odd.mp4";
  write_demo_movie(mp4, 5, 161, 241);
  EXPECT_EQ(wetsilo::testing::ffprobe_video(mp4), "162,242,5");
  const fs::path gif = out_dir() / "demo.gif";
  write_demo_movie(gif, 4, 120, 180);
  EXPECT_EQ(wetsilo::testing::ffprobe_video(gif), "120,180,4");
}

TEST(PictureMovie, ScaledDownToTheGivenWidth) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const fs::path gif = out_dir() / "small.gif";
  write_demo_movie(gif, 3, 200, 300, 99);  // 99 -> 100 wide (even), 150 high
  EXPECT_EQ(wetsilo::testing::ffprobe_video(gif), "100,150,3");
  const fs::path mp4 = out_dir() / "small.mp4";
  write_demo_movie(mp4, 3, 200, 300, 80);
  EXPECT_EQ(wetsilo::testing::ffprobe_video(mp4), "80,120,3");
  EXPECT_THROW(MovieWriter(out_dir() / "x.gif", 64, 64, MovieOptions{25.0, 20, "ffmpeg", -1}), std::invalid_argument);
}

TEST(PictureMovie, ClearErrors) {
  // ffmpeg missing: the constructor says which program and why.
  try {
    MovieWriter m(out_dir() / "x.mp4", 64, 64, MovieOptions{25.0, 20, "/nonexistent/ffmpeg"});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ffmpeg"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MovieWriter(out_dir() / "x.avi", 64, 64), std::invalid_argument);
  EXPECT_THROW(MovieWriter(out_dir() / "x.mp4", 64, 64, MovieOptions{0.0}), std::invalid_argument);
  if (!have_ffmpeg()) return;
  {
    MovieWriter m(out_dir() / "y.mp4", 64, 64);
    Image wrong{32, 32, std::vector<std::uint8_t>(32 * 32 * 4, 255)};
    EXPECT_THROW(m.add_frame(wrong), std::invalid_argument);
  }  // destroyed unclosed: no partial file is left
  EXPECT_FALSE(fs::exists(out_dir() / "y.mp4.part"));
  EXPECT_FALSE(fs::exists(out_dir() / "y.mp4"));
  // An output folder that does not exist: a clear error at once.
  EXPECT_THROW(MovieWriter("/nonexistent_dir/z.mp4", 64, 64), std::runtime_error);
  // The encoder exits with status 1 ("false" stands in for a failing ffmpeg):
  // add_frame or close reports it, and no movie is left behind.
  const fs::path failed = out_dir() / "failed.mp4";
  try {
    MovieWriter m(failed, 64, 64, MovieOptions{25.0, 20, "false"});
    const Image white{64, 64, std::vector<std::uint8_t>(64 * 64 * 4, 255)};
    for (int k = 0; k < 50; ++k) m.add_frame(white);
    m.close();
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("exited with status 1") != std::string::npos ||
                what.find("stopped reading") != std::string::npos)
        << what;
  }
  EXPECT_FALSE(fs::exists(failed));
  EXPECT_FALSE(fs::exists(failed.string() + ".part"));
}
