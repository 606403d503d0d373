// Movies of a run: snapshot images piped as raw BGRA video into ffmpeg.
//
// ffmpeg (Debian package ffmpeg) is started with posix_spawnp, its standard
// input a pipe, its messages in `<out>.ffmpeg.log`; the movie is written to
// `<out>.part` and renamed into place once ffmpeg exits with status 0.
//   .mp4: -c:v libx264 -pix_fmt yuv420p; odd sizes are padded by one white
//         pixel (yuv420p needs even dimensions).
//   .gif: one palette for the whole movie (palettegen + paletteuse).
//   MovieOptions::scale_width_px scales either (lanczos) before encoding.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>

#include "wetsilo/pictures/frame.hpp"
#include "wetsilo/pictures/snapshot.hpp"

namespace wetsilo::io {

struct MovieOptions {
  double fps = 25.0;
  int crf = 20;                  ///< libx264 quality (0 lossless .. 51); mp4 only
  std::string ffmpeg = "ffmpeg";  ///< program, looked up on PATH
  /// > 0: ffmpeg scales the frames down to this width (rounded up to even),
  /// the height in proportion; 0: the frames' size.
  int scale_width_px = 0;
};

class MovieWriter {
 public:
  /// Starts ffmpeg; throws std::runtime_error when it cannot be started
  /// (e.g. not installed) and std::invalid_argument on a bad size, fps or
  /// extension (.mp4 or .gif).
  MovieWriter(std::filesystem::path out, int width_px, int height_px, MovieOptions options = {});
  /// Without close(): stops ffmpeg and removes the partial movie.
  ~MovieWriter();
  MovieWriter(const MovieWriter&) = delete;
  MovieWriter& operator=(const MovieWriter&) = delete;

  /// Appends one frame; it must be width_px x height_px. Throws
  /// std::runtime_error, with ffmpeg's last messages, if ffmpeg has died.
  void add_frame(const Image& image);
  /// Renders `frame` with `options` (whose size must match) and appends it.
  void add_frame(const Frame& frame, const SnapshotOptions& options);

  /// Ends the input, waits for ffmpeg and checks its exit status; throws
  /// std::runtime_error with ffmpeg's last messages when it failed.
  void close();

  int frame_count() const { return frames_; }
  const std::filesystem::path& path() const { return out_; }

 private:
  void abort() noexcept;
  std::string log_tail() const;

  std::filesystem::path out_;
  std::filesystem::path part_;
  std::filesystem::path log_;
  int width_ = 0;
  int height_ = 0;
  int frames_ = 0;
  int pipe_fd_ = -1;
  pid_t pid_ = -1;
};

}  // namespace wetsilo::io
