// Outside readers of the pictures: ffprobe for movies, python3-vtk9 for VTK
// files (tests/tools/read_vtk.py), shared by the unit and regression tests.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

namespace wetsilo::testing {

inline bool have_ffmpeg() {
  static const bool ok = std::system("command -v ffmpeg >/dev/null 2>&1 && "
                                     "command -v ffprobe >/dev/null 2>&1") == 0;
  return ok;
}

/// ffprobe's decoded frame count and size of the first video stream: "W,H,N".
inline std::string ffprobe_video(const std::filesystem::path& movie) {
  const std::string cmd = "ffprobe -v error -count_frames -select_streams v:0 "
                          "-show_entries stream=nb_read_frames,width,height -of csv=p=0 '" +
                          movie.string() + "'";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) return {};
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, pipe.get())) out += buf;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

/// The first python3 that can import VTK: Debian's python3-vtk9 belongs to
/// /usr/bin/python3, which a python3 earlier on PATH (pyenv, venv) may lack.
/// Empty when there is none.
inline const std::string& python_with_vtk() {
  static const std::string found = [] {
    for (const char* py : {"/usr/bin/python3", "python3"}) {
      const std::string cmd = std::string(py) + " -c 'import vtkmodules.vtkIOXML' >/dev/null 2>&1";
      if (std::system(cmd.c_str()) == 0) return std::string(py);
    }
    return std::string();
  }();
  return found;
}

inline bool have_python_vtk() { return !python_with_vtk().empty(); }

/// Runs the VTK reader script on `file`; its JSON, or null (with a failure) on error.
inline nlohmann::json read_with_vtk(const std::filesystem::path& file) {
  const std::filesystem::path script = std::filesystem::path(WETSILO_SOURCE_DIR) / "tests" / "tools" / "read_vtk.py";
  const std::filesystem::path out = file.string() + ".json";
  const std::string cmd =
      python_with_vtk() + " '" + script.string() + "' '" + file.string() + "' > '" + out.string() + "'";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    ADD_FAILURE() << cmd << " failed with status " << rc;
    return nullptr;
  }
  std::ifstream in(out);
  return nlohmann::json::parse(in);
}

}  // namespace wetsilo::testing
