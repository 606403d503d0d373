#include "wetsilo/neighbor/contact_list.hpp"

#include "wetsilo/neighbor/compressed_rows.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace wetsilo {
namespace {

/// The largest radius (0 for none). Not inlined: in build(), whose frame
/// holds it for a lambda, GCC stored and reloaded it per particle (5 % of a
/// 10^3-disk build).
[[gnu::noinline]] double largest_radius(const Particles& p) {
  double rmax = 0.0;
  for (const double r : p.radius) rmax = std::max(rmax, r);
  return rmax;
}

/// row(i) for i in [0, n), on nt threads when nt > 1; with one thread no
/// parallel region is entered (its entry costs a build of 10^3 disks some
/// 5 %). The rows must be independent.
template <class Row>
void each_row(int nt, std::size_t n, Row&& row) {
  if (nt <= 1) {
    for (std::size_t i = 0; i < n; ++i) row(i);
    return;
  }
  const auto rows = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for num_threads(nt) schedule(static)
  for (std::ptrdiff_t r = 0; r < rows; ++r) row(static_cast<std::size_t>(r));
}

struct Grid {
  double x0 = 0, y0 = 0, cell = 1;
  long nx = 1, ny = 1;
  [[nodiscard]] long cx(double x) const { return std::clamp(static_cast<long>((x - x0) / cell), 0L, nx - 1); }
  [[nodiscard]] long cy(double y) const { return std::clamp(static_cast<long>((y - y0) / cell), 0L, ny - 1); }
};

Grid make_grid(const Particles& p, double cell) {
  double xmin = std::numeric_limits<double>::max(), ymin = xmin;
  double xmax = std::numeric_limits<double>::lowest(), ymax = xmax;
  for (const Vec& x : p.position) {
    xmin = std::min(xmin, x.x);
    xmax = std::max(xmax, x.x);
    ymin = std::min(ymin, x.y);
    ymax = std::max(ymax, x.y);
  }
  Grid g;
  g.x0 = xmin;
  g.y0 = ymin;
  // Cap the number of cells (a stray particle far away must not allocate a
  // huge grid); larger cells stay correct, only slower.
  const double max_cells = 4.0 * static_cast<double>(p.size()) + 1024.0;
  double c = cell;
  for (;;) {
    const double nx = std::floor((xmax - xmin) / c) + 1.0;
    const double ny = std::floor((ymax - ymin) / c) + 1.0;
    if (nx * ny <= max_cells) {
      g.nx = static_cast<long>(nx);
      g.ny = static_cast<long>(ny);
      break;
    }
    c *= 1.5;
  }
  g.cell = c;
  return g;
}

/// Each particle's cell (and, with column, the cell's column: the pair
/// search reads it rather than divide) and the particles by cell.
void bin_particles(const Particles& p, const Grid& g, std::vector<std::uint32_t>& start,
                   std::vector<std::uint32_t>& items, std::vector<std::uint32_t>& cell_of,
                   std::vector<std::uint32_t>* column = nullptr) {
  cell_of.resize(p.size());
  if (column != nullptr) column->resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const long cx = g.cx(p.position[i].x);
    cell_of[i] = static_cast<std::uint32_t>(g.cy(p.position[i].y) * g.nx + cx);
    if (column != nullptr) (*column)[i] = static_cast<std::uint32_t>(cx);
  }
  fill_rows(static_cast<std::size_t>(g.nx * g.ny), start, items, [&](auto&& put) {
    for (std::size_t i = 0; i < p.size(); ++i) put(cell_of[i], static_cast<std::uint32_t>(i));
  });
}

/// Compressed rows from (owner << 32 | partner) candidates, band after band:
/// a counting sort by owner (linear time), stable, so a row keeps the
/// candidates' order.
void to_rows(const std::vector<std::vector<std::uint64_t>>& bands, std::size_t n_owner, ContactList& list) {
  fill_rows(n_owner, list.first, list.partner, [&](auto&& put) {
    for (const auto& cand : bands)
      for (const std::uint64_t c : cand) put(c >> 32, static_cast<std::uint32_t>(c & 0xffffffffu));
  });
}

// fill(t, out) for every band t on one thread each, out being band t's
// candidate vector moved out for the call: a vector of the thread's own (the
// bands' headers share a cache line, and a push_back on a shared one costs
// the other thread its line).
template <class Fill>
void fill_bands(std::vector<std::vector<std::uint64_t>>& bands, Fill&& fill) {
  const int nt = static_cast<int>(bands.size());
  if (nt == 1) {  // no parallel region (each_row)
    fill(0, bands[0]);
    return;
  }
#pragma omp parallel for num_threads(nt) schedule(static, 1)
  for (int t = 0; t < nt; ++t) {
    std::vector<std::uint64_t> out = std::move(bands[static_cast<std::size_t>(t)]);
    fill(t, out);
    bands[static_cast<std::size_t>(t)] = std::move(out);
  }
}

/// The first slot (or cell-order position) of band t of nt over `count`.
long band_start(long count, int t, int nt) { return count * t / nt; }

/// Band t of the pair search: the cell rows from the first whose particles
/// start at or after slot n t / nt in cell order (nt + 1 entries, the last g.ny).
std::vector<long> pair_band_rows(const Grid& g, const std::vector<std::uint32_t>& cell_start, std::size_t n,
                                 int nt) {
  std::vector<long> band_row(static_cast<std::size_t>(nt) + 1, g.ny);
  band_row[0] = 0;
  for (int t = 1; t < nt; ++t) {
    const auto want = static_cast<std::uint32_t>(band_start(static_cast<long>(n), t, nt));
    long row = band_row[static_cast<std::size_t>(t) - 1];  // the row starts do not decrease
    while (row < g.ny && cell_start[static_cast<std::size_t>(row * g.nx)] < want) ++row;
    band_row[static_cast<std::size_t>(t)] = row;
  }
  return band_row;
}

/// The pairs closer than their radii plus `cut_extra`, as (owner << 32 |
/// other) with the owner the smaller id: each particle against those after
/// it in its own cell and in the half of the neighbour cells ahead of it,
/// one band of cell rows per thread. In cell order, that half is two runs
/// of cell_items: the rest of its cell with the cell to its right, and the
/// three cells above. The particles are visited, not the cells (most of a
/// discharging silo's grid is empty), and each run is tested without a
/// branch on the outcome. The order of the candidates does not matter: the
/// rows are ordered by partner id after (order_pairs_with_histories).
void find_pair_candidates(const Particles& p, const Grid& g, const std::vector<std::uint32_t>& cell_start,
                          const std::vector<std::uint32_t>& cell_items, const std::vector<std::uint32_t>& cell_of,
                          const std::vector<std::uint32_t>& column, const std::vector<long>& band_row, double cut_extra,
                          std::vector<std::vector<std::uint64_t>>& bands) {
  const Vec* const x = p.position.data();
  const double* const r = p.radius.data();
  const ParticleId* const id = p.id.data();
  const std::uint32_t* const start = cell_start.data();
  const std::uint32_t* const items = cell_items.data();
  const auto nx = static_cast<std::uint32_t>(g.nx), cells = static_cast<std::uint32_t>(g.nx * g.ny);
  fill_bands(bands, [&](int t, std::vector<std::uint64_t>& out) {
    const std::uint32_t a0 = start[static_cast<std::size_t>(band_row[static_cast<std::size_t>(t)] * g.nx)];
    const std::uint32_t a1 = start[static_cast<std::size_t>(band_row[static_cast<std::size_t>(t) + 1] * g.nx)];
    std::size_t n = 0;
    for (std::uint32_t a = a0; a < a1; ++a) {
      const std::uint32_t i = items[a], c = cell_of[i];
      const std::uint32_t cx = column[i];
      const std::uint32_t run1_end = start[cx + 1 < nx ? c + 2 : c + 1];
      std::uint32_t run2 = 0, run2_end = 0;
      if (const std::uint32_t row = c - cx + nx; row < cells) {  // the row above (no division)
        run2 = start[row + (cx > 0 ? cx - 1 : 0)];
        run2_end = start[row + std::min(cx + 1, nx - 1) + 1];
      }
      // Room for every candidate of the two runs (each is written, kept or not).
      const std::size_t room = n + (run1_end - a) + (run2_end - run2);
      if (out.size() < room) out.resize(2 * room);
      std::uint64_t* const o = out.data();
      const Vec xi = x[i];
      const double ri = r[i];
      const ParticleId idi = id[i];
      const auto test = [&](std::uint32_t b) {
        const std::uint32_t j = items[b];
        const double cut = ri + r[j] + cut_extra;
        const bool i_owns = idi < id[j];
        const std::uint64_t owner = i_owns ? i : j, other = i_owns ? j : i;
        o[n] = owner << 32 | other;
        n += norm2(x[j] - xi) >= cut * cut ? 0 : 1;
      };
      for (std::uint32_t b = a + 1; b < run1_end; ++b) test(b);
      for (std::uint32_t b = run2; b < run2_end; ++b) test(b);
    }
    out.resize(n);
  });
}

/// Within a row, partners ordered by id (independent of slot order); then
/// the histories of the last archive. Rows are independent.
void order_pairs_with_histories(const Particles& p, const HistoryArchive& archive, int nt, ContactList& pairs) {
  pairs.history.assign(pairs.size(), ContactHistory{});
  const ParticleId* const id = p.id.data();
  const auto row = [&](std::size_t i) {
    std::uint32_t* const a = pairs.partner.data() + pairs.first[i];
    const std::uint32_t m = pairs.first[i + 1] - pairs.first[i];
    // By partner id: an insertion sort for the few entries of a row (ids
    // are distinct, so any sort gives this order).
    if (m <= 16) {
      for (std::uint32_t u = 1; u < m; ++u) {
        const std::uint32_t v = a[u];
        const ParticleId key = id[v];
        std::uint32_t w = u;
        for (; w > 0 && key < id[a[w - 1]]; --w) a[w] = a[w - 1];
        a[w] = v;
      }
    } else {
      std::sort(a, a + m, [&](std::uint32_t x, std::uint32_t y) { return id[x] < id[y]; });
    }
    for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k)
      if (const ContactHistory* h = archive.find(id[i], id[pairs.partner[k]])) pairs.history[k] = *h;
  };
  each_row(nt, p.size(), row);
}

/// The active walls, prepared, and the index of each among all walls.
struct ActiveWalls {
  std::vector<PreparedSegment> prepared;
  std::vector<std::uint32_t> index;
  explicit ActiveWalls(const std::vector<Segment>& walls) {
    for (std::size_t w = 0; w < walls.size(); ++w)
      if (walls[w].active) {
        prepared.push_back(prepare(walls[w]));
        index.push_back(static_cast<std::uint32_t>(w));
      }
  }
};

/// Each wall is entered in the cells within `grow` (the largest reach) of
/// it, so a particle tests only the walls of its own cell (a floor of 10^5
/// segments costs what a few walls do). Per row of cells, the cells in x of
/// the part of the wall within the row's band grown by `grow`, grown by
/// `grow`: a particle of the row within `grow` of the wall has its closest
/// point in that part (a slanted hopper wall enters some 3 cells a row, not
/// the rows of its bounding box). The rows at the grid's edges reach to
/// infinity (the clamped cells), and a slack of 10^-6 of a cell covers the
/// rounding. Cell lists hold the walls ascending, so the rows come out
/// ordered by wall index.
void bin_walls(const ActiveWalls& walls, const Grid& g, double grow, std::vector<std::uint32_t>& start,
               std::vector<std::uint32_t>& items) {
  const std::vector<PreparedSegment>& prepared = walls.prepared;
  const double gx1 = g.x0 + static_cast<double>(g.nx) * g.cell, gy1 = g.y0 + static_cast<double>(g.ny) * g.cell;
  const double slack = 1e-6 * g.cell, inf = std::numeric_limits<double>::infinity();
  const auto each_cell = [&](std::size_t a, auto&& fn) {
    const Vec p0 = prepared[a].a, d = prepared[a].ab;
    const Vec lo{std::min(p0.x, p0.x + d.x) - grow, std::min(p0.y, p0.y + d.y) - grow};
    const Vec hi{std::max(p0.x, p0.x + d.x) + grow, std::max(p0.y, p0.y + d.y) + grow};
    if (!(hi.x >= g.x0 && lo.x <= gx1 && hi.y >= g.y0 && lo.y <= gy1)) return;  // away from every particle
    const double reach = grow + slack;
    for (long cy = g.cy(lo.y); cy <= g.cy(hi.y); ++cy) {
      // The row's band of y, grown.
      const double y0 = cy == 0 ? -inf : g.y0 + static_cast<double>(cy) * g.cell - reach;
      const double y1 = cy == g.ny - 1 ? inf : g.y0 + static_cast<double>(cy + 1) * g.cell + reach;
      // The wall's parameters t in [0, 1] within the band.
      double t0 = 0.0, t1 = 1.0;
      if (d.y != 0.0) {
        const double ta = (y0 - p0.y) / d.y, tb = (y1 - p0.y) / d.y;
        t0 = std::max(t0, std::min(ta, tb));
        t1 = std::min(t1, std::max(ta, tb));
        if (!(t0 <= t1)) continue;
      } else if (!(p0.y >= y0 && p0.y <= y1)) {
        continue;
      }
      const double xa = p0.x + t0 * d.x, xb = p0.x + t1 * d.x;
      const long c0 = g.cx(std::min(xa, xb) - reach), c1 = g.cx(std::max(xa, xb) + reach);
      for (long cx = c0; cx <= c1; ++cx) fn(static_cast<std::size_t>(cy * g.nx + cx));
    }
  };
  fill_rows(static_cast<std::size_t>(g.nx * g.ny), start, items, [&](auto&& put) {
    for (std::size_t a = 0; a < prepared.size(); ++a)
      each_cell(a, [&](std::size_t c) { put(c, static_cast<std::uint32_t>(a)); });
  });
}

/// The (particle << 32 | wall index) within the particle's radius plus
/// `cut_extra` of a wall of its cell, one band of particle slots per thread.
void find_wall_candidates(const Particles& p, const Grid& g, const ActiveWalls& walls,
                          const std::vector<std::uint32_t>& start, const std::vector<std::uint32_t>& items,
                          double cut_extra, std::vector<std::vector<std::uint64_t>>& bands) {
  const std::size_t n = p.size();
  const int nt = static_cast<int>(bands.size());
  fill_bands(bands, [&](int t, std::vector<std::uint64_t>& out) {
    const auto i0 = static_cast<std::size_t>(band_start(static_cast<long>(n), t, nt));
    const auto i1 = static_cast<std::size_t>(band_start(static_cast<long>(n), t + 1, nt));
    for (std::size_t i = i0; i < i1; ++i) {
      const double cut = p.radius[i] + cut_extra;
      const auto c = static_cast<std::size_t>(g.cy(p.position[i].y) * g.nx + g.cx(p.position[i].x));
      for (std::uint32_t e = start[c]; e < start[c + 1]; ++e) {
        const std::uint32_t a = items[e];
        if (closest_on_segment2(walls.prepared[a], p.position[i]).distance2 < cut * cut)
          out.push_back(std::uint64_t{i} << 32 | walls.index[a]);
      }
    }
  });
}

/// The wall list's per-entry arrays, with the histories of the last archive.
void fill_wall_histories(const Particles& p, const HistoryArchive& archive, ContactList& wall_list) {
  wall_list.history.assign(wall_list.size(), ContactHistory{});
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::uint32_t k = wall_list.first[i]; k < wall_list.first[i + 1]; ++k)
      if (const ContactHistory* h = archive.find(p.id[i], wall_list.partner[k])) wall_list.history[k] = *h;
}

}  // namespace

void HistoryArchive::store(const ContactList& list, const Particles& p, bool pairs, int threads) {
  ParticleId max_id = 0;
  for (ParticleId id : p.id) max_id = std::max(max_id, id);
  first_by_id.assign(static_cast<std::size_t>(max_id) + 2, 0);
  const std::size_t n = p.size();
  if (list.first.size() != n + 1) {  // nothing built for these particles yet
    key.clear();
    history.clear();
    return;
  }
  for (std::size_t i = 0; i < n; ++i) first_by_id[p.id[i] + 1] = list.first[i + 1] - list.first[i];
  for (std::size_t k = 1; k < first_by_id.size(); ++k) first_by_id[k] += first_by_id[k - 1];
  key.resize(list.size());
  history.resize(list.size());
  each_row(threads, n, [&](std::size_t i) {  // rows are independent
    std::uint32_t out = first_by_id[p.id[i]];
    for (std::uint32_t k = list.first[i]; k < list.first[i + 1]; ++k, ++out) {
      key[out] = pairs ? p.id[list.partner[k]] : list.partner[k];
      history[out] = list.history[k];
    }
  });
}

const ContactHistory* HistoryArchive::find(ParticleId owner, std::uint32_t k) const {
  if (static_cast<std::size_t>(owner) + 1 >= first_by_id.size()) return nullptr;
  for (std::uint32_t e = first_by_id[owner]; e < first_by_id[owner + 1]; ++e)
    if (key[e] == k) return &history[e];
  return nullptr;
}

void NeighborSearch::archive(const Particles& p, const ContactList& pairs, const ContactList& wall_list) {
  const int nt = threads_for(p.size());
  archive_pairs_.store(pairs, p, true, nt);
  archive_walls_.store(wall_list, p, false, nt);
}

std::vector<std::size_t> NeighborSearch::spatial_order(const Particles& p, double cell) const {
  std::vector<std::size_t> order;
  if (p.empty()) return order;
  const Grid g = make_grid(p, cell);
  std::vector<std::uint32_t> start, items, cell_of;
  bin_particles(p, g, start, items, cell_of);
  order.assign(items.begin(), items.end());
  return order;
}

void NeighborSearch::build(const Particles& p, const std::vector<Segment>& walls, const NeighborParams& np,
                           ContactList& pairs, ContactList& wall_list) {
  const std::size_t n = p.size();

  const double rmax = largest_radius(p);
  const double pair_cut_extra = np.pair_reach + np.skin;
  const double cell = std::max(2.0 * rmax + pair_cut_extra, 1e-12);

  // Threads take bands of consecutive cell rows (pairs) or particle slots
  // (walls), each into its own candidate vector; read in band order, they are
  // the serial candidates, so the lists do not depend on the thread count
  // (nor on where the bands end). The pair bands hold equal numbers of
  // particles, not of rows: in a discharging silo the lower rows hold only
  // the sparse stream below the outlet.
  const int nt = threads_for(n);
  bands_.resize(static_cast<std::size_t>(nt));
  for (auto& b : bands_) b.clear();
  Grid g;
  if (n > 0) {
    g = make_grid(p, cell);
    bin_particles(p, g, cell_start_, cell_items_, cell_of_, &cell_column_);
    find_pair_candidates(p, g, cell_start_, cell_items_, cell_of_, cell_column_, pair_band_rows(g, cell_start_, n, nt),
                         pair_cut_extra, bands_);
  }
  to_rows(bands_, n, pairs);
  order_pairs_with_histories(p, archive_pairs_, nt, pairs);

  for (auto& b : bands_) b.clear();
  const double wall_extra = np.wall_reach + np.skin;
  const ActiveWalls active(walls);
  if (n > 0 && !active.prepared.empty()) {
    bin_walls(active, g, rmax + wall_extra, wall_cell_start_, wall_cell_items_);
    find_wall_candidates(p, g, active, wall_cell_start_, wall_cell_items_, wall_extra, bands_);
  }
  to_rows(bands_, n, wall_list);
  fill_wall_histories(p, archive_walls_, wall_list);
}

namespace {
template <class V>
std::size_t bytes_of(const V& v) {
  return v.capacity() * sizeof(typename V::value_type);
}
}  // namespace

std::size_t ContactList::memory_bytes() const {
  return bytes_of(first) + bytes_of(partner) + bytes_of(history);
}

std::size_t NeighborSearch::memory_bytes() const {
  std::size_t b = bytes_of(cell_start_) + bytes_of(cell_items_) + bytes_of(cell_of_) + bytes_of(cell_column_) +
                  bytes_of(wall_cell_start_) +
                  bytes_of(wall_cell_items_);
  for (const auto& band : bands_) b += bytes_of(band);
  for (const HistoryArchive* a : {&archive_pairs_, &archive_walls_})
    b += bytes_of(a->first_by_id) + bytes_of(a->key) + bytes_of(a->history);
  return b;
}

}  // namespace wetsilo
