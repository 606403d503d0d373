#include "wetsilo/pictures/movie.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>

extern char** environ;

namespace wetsilo::io {

namespace {

/// Writes all of `data` to `fd`. SIGPIPE is blocked in this thread while
/// writing, so a dead ffmpeg gives EPIPE (returned as false) instead of
/// killing the process; a SIGPIPE left pending by it is consumed.
bool write_all(int fd, const std::uint8_t* data, std::size_t n) {
  sigset_t pipe_set, old_set;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_set);
  bool ok = true;
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      ok = false;
      break;
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
  if (!ok && errno == EPIPE) {
    const timespec zero{0, 0};
    sigtimedwait(&pipe_set, nullptr, &zero);
  }
  pthread_sigmask(SIG_SETMASK, &old_set, nullptr);
  return ok;
}

std::string fps_text(double fps) { return fmt::format("{}", fps); }

/// Throws std::invalid_argument, naming the value, on a bad extension, size, fps, scale or crf.
void check_movie(const std::filesystem::path& out, const std::string& ext, int width, int height,
                 const MovieOptions& options) {
  if (ext != ".mp4" && ext != ".gif") {
    throw std::invalid_argument("MovieWriter: " + out.string() +
                                ": extension must be .mp4 or .gif");
  }
  if (width < 2 || height < 2 || width > 16384 || height > 16384) {
    throw std::invalid_argument(fmt::format(
        "MovieWriter: width_px = {}, height_px = {}: each must be in [2, 16384]", width,
        height));
  }
  if (!(options.fps > 0.0) || !std::isfinite(options.fps)) {
    throw std::invalid_argument(fmt::format("MovieWriter: fps = {} must be > 0", options.fps));
  }
  if (options.scale_width_px < 0 || options.scale_width_px > 16384) {
    throw std::invalid_argument(
        fmt::format("MovieWriter: scale_width_px = {} must be in [0, 16384]", options.scale_width_px));
  }
  if (options.crf < 0 || options.crf > 51) {
    throw std::invalid_argument(fmt::format("MovieWriter: crf = {} must be in [0, 51]", options.crf));
  }
}

/// ffmpeg's command line: raw BGRA frames of width x height on standard
/// input, the movie (.mp4 or .gif, by `ext`) into `part`.
std::vector<std::string> ffmpeg_args(const MovieOptions& options, const std::string& ext, int width,
                                     int height, const std::filesystem::path& part) {
  std::vector<std::string> args = {options.ffmpeg, "-hide_banner", "-nostats", "-loglevel",
                                   "error", "-y", "-f", "rawvideo", "-pix_fmt", "bgra", "-s",
                                   fmt::format("{}x{}", width, height), "-r",
                                   fps_text(options.fps), "-i", "-"};
  // scale first (to an even width, -2: an even height in proportion), then
  // pad odd sizes for yuv420p.
  const std::string scale =
      options.scale_width_px > 0
          ? fmt::format("scale={}:-2:flags=lanczos,", options.scale_width_px + options.scale_width_px % 2)
          : std::string();
  if (ext == ".mp4") {
    args.emplace_back("-vf");
    args.push_back(scale + "pad=ceil(iw/2)*2:ceil(ih/2)*2:color=white");
    for (const char* a : {"-c:v", "libx264", "-pix_fmt", "yuv420p", "-movflags", "+faststart"}) {
      args.emplace_back(a);
    }
    args.emplace_back("-crf");
    args.push_back(fmt::format("{}", options.crf));
    args.emplace_back("-f");
    args.emplace_back("mp4");
  } else {
    args.emplace_back("-vf");
    args.push_back(scale + "split[a][b];[a]palettegen=stats_mode=full[p];[b][p]paletteuse");
    args.emplace_back("-f");
    args.emplace_back("gif");
  }
  args.push_back(part.string());
  return args;
}

/// Starts `args` (the program looked up on PATH) with `input` as its
/// standard input, its output discarded and its messages in `log`; the
/// posix_spawnp result (0: started, `pid` set).
int spawn_ffmpeg(std::vector<std::string>& args, int input, const std::filesystem::path& log, pid_t& pid) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, input, STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // ffmpeg starts with no signal blocked, whichever thread spawns it (the
  // pictures' worker blocks the stop signals: RunPictures::State::work).
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  const int rc = posix_spawnp(&pid, argv[0], &actions, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  return rc;
}

}  // namespace

MovieWriter::MovieWriter(std::filesystem::path out, int width_px, int height_px,
                         MovieOptions options)
    : out_(std::move(out)), width_(width_px), height_(height_px) {
  const auto ext = out_.extension().string();
  check_movie(out_, ext, width_, height_, options);
  part_ = out_;
  part_ += ".part";
  log_ = out_;
  log_ += ".ffmpeg.log";
  std::vector<std::string> args = ffmpeg_args(options, ext, width_, height_, part_);

  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("MovieWriter: pipe: ") + std::strerror(errno));
  }
  const int rc = spawn_ffmpeg(args, fds[0], log_, pid_);
  ::close(fds[0]);
  if (rc != 0) {
    ::close(fds[1]);
    pid_ = -1;
    std::error_code ec;
    std::filesystem::remove(log_, ec);
    throw std::runtime_error(fmt::format(
        "MovieWriter: cannot start '{}': {}{}", options.ffmpeg, std::strerror(rc),
        rc == ENOENT ? " (is ffmpeg installed? Debian package: ffmpeg)" : ""));
  }
  pipe_fd_ = fds[1];
}

MovieWriter::~MovieWriter() { abort(); }

void MovieWriter::abort() noexcept {
  if (pipe_fd_ >= 0) {
    ::close(pipe_fd_);
    pipe_fd_ = -1;
  }
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    std::error_code ec;
    std::filesystem::remove(part_, ec);
    std::filesystem::remove(log_, ec);
  }
}

std::string MovieWriter::log_tail() const {
  std::ifstream in(log_);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::string out;
  const std::size_t first = lines.size() > 8 ? lines.size() - 8 : 0;
  for (std::size_t i = first; i < lines.size(); ++i) out += "\n  " + lines[i];
  return out.empty() ? std::string(" (no messages)") : out;
}

void MovieWriter::add_frame(const Image& image) {
  if (pipe_fd_ < 0) throw std::logic_error("MovieWriter::add_frame after close()");
  if (image.width != width_ || image.height != height_ ||
      image.bgra.size() != static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 4) {
    throw std::invalid_argument(fmt::format("MovieWriter: frame is {}x{}, the movie is {}x{}",
                                            image.width, image.height, width_, height_));
  }
  if (!write_all(pipe_fd_, image.bgra.data(), image.bgra.size())) {
    const std::string why = std::strerror(errno);
    ::close(pipe_fd_);
    pipe_fd_ = -1;
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    const std::string tail = log_tail();
    std::error_code ec;
    std::filesystem::remove(part_, ec);
    throw std::runtime_error(fmt::format("MovieWriter: ffmpeg stopped reading frames for {} ({}); "
                                         "its messages (also in {}):{}",
                                         out_.string(), why, log_.string(), tail));
  }
  ++frames_;
}

void MovieWriter::add_frame(const Frame& frame, const SnapshotOptions& options) {
  add_frame(render_snapshot_image(frame, options));
}

void MovieWriter::close() {
  if (pid_ < 0) throw std::logic_error("MovieWriter::close after close() or a failed add_frame");
  ::close(pipe_fd_);
  pipe_fd_ = -1;
  int status = 0;
  pid_t r;
  while ((r = ::waitpid(pid_, &status, 0)) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  std::error_code ec;
  if (r < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = r < 0                ? std::string("could not be waited for")
                            : WIFEXITED(status) ? fmt::format("exited with status {}",
                                                              WEXITSTATUS(status))
                                                : fmt::format("was killed by signal {}",
                                                              WTERMSIG(status));
    const std::string tail = log_tail();
    std::filesystem::remove(part_, ec);
    throw std::runtime_error(fmt::format("MovieWriter: ffmpeg {} writing {} ({} frames); its "
                                         "messages (also in {}):{}",
                                         how, out_.string(), frames_, log_.string(), tail));
  }
  if (frames_ == 0) {
    std::filesystem::remove(part_, ec);
    std::filesystem::remove(log_, ec);
    throw std::runtime_error("MovieWriter: no frames were added to " + out_.string());
  }
  std::filesystem::rename(part_, out_, ec);
  if (ec) {
    throw std::runtime_error("MovieWriter: cannot rename " + part_.string() + " to " +
                             out_.string() + ": " + ec.message());
  }
  std::filesystem::remove(log_, ec);
}

}  // namespace wetsilo::io
