#include "wetsilo/config/state_file.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "wetsilo/config/config_reader.hpp"

namespace wetsilo {

std::vector<InitialDisk> read_disk_file(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  if (!in) throw ConfigError(fmt::format("config error: {} = \"{}\": cannot open the file", key, path));
  const auto bad = [&](std::size_t line, const std::string& why) {
    return ConfigError(fmt::format("config error: {} = \"{}\": line {}: {}", key, path, line, why));
  };
  std::vector<std::pair<long, InitialDisk>> rows;
  std::string line;
  std::size_t lineno = 0;
  // Column positions (LAMMPS dump) or the plain order.
  int cid = 0, cx = 1, cy = 2, cr = 3, cvx = 4, cvy = 5, cw = 6;
  bool in_atoms = true, dump = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (lineno == 1 && line.rfind("ITEM:", 0) == 0) {
      dump = true;
      in_atoms = false;
    }
    if (dump && line.rfind("ITEM:", 0) == 0) {
      in_atoms = line.rfind("ITEM: ATOMS", 0) == 0;
      if (in_atoms) {
        std::istringstream hs(line.substr(11));
        std::map<std::string, int> col;
        std::string name;
        for (int k = 0; hs >> name; ++k) col[name] = k;
        const auto at = [&](const char* n) { return col.count(n) ? col[n] : -1; };
        cid = at("id");
        cx = at("x");
        cy = at("y");
        cr = at("radius");
        cvx = at("vx");
        cvy = at("vy");
        cw = at("omegaz");
        if (cid < 0 || cx < 0 || cy < 0 || cr < 0) throw bad(lineno, "the ATOMS line needs id x y radius");
      }
      continue;
    }
    if (!in_atoms || line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::vector<double> v;
    double d = 0.0;
    while (ls >> d) v.push_back(d);
    if (!ls.eof()) throw bad(lineno, "not a number");
    const auto need = static_cast<std::size_t>(std::max({cid, cx, cy, cr}) + 1);
    if (v.size() < need) throw bad(lineno, fmt::format("expected at least {} columns, found {}", need, v.size()));
    const auto opt = [&](int c) { return c >= 0 && static_cast<std::size_t>(c) < v.size() ? v[static_cast<std::size_t>(c)] : 0.0; };
    InitialDisk disk{{v[static_cast<std::size_t>(cx)], v[static_cast<std::size_t>(cy)]},
                     v[static_cast<std::size_t>(cr)],
                     {opt(cvx), opt(cvy)},
                     opt(cw)};
    if (!(disk.radius > 0.0) || !std::isfinite(disk.position.x) || !std::isfinite(disk.position.y))
      throw bad(lineno, "a disk needs a finite position and a radius > 0");
    rows.emplace_back(std::lround(v[static_cast<std::size_t>(cid)]), disk);
  }
  if (rows.empty()) throw ConfigError(fmt::format("config error: {} = \"{}\": no disks in the file", key, path));
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<InitialDisk> out;
  for (auto& r : rows) out.push_back(r.second);
  return out;
}

}  // namespace wetsilo
