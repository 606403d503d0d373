#include "wetsilo/silo/avalanche.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>

#include "wetsilo/core/rng.hpp"
#include "wetsilo/silo/geometry.hpp"

namespace wetsilo {

double kolmogorov_smirnov_p_value(double d, std::size_t n) {
  if (n == 0) return 1.0;
  const double sn = std::sqrt(static_cast<double>(n));
  // Stephens (1970): the asymptotic law holds for n >= 5 or so with this factor.
  const double z = (sn + 0.12 + 0.11 / sn) * d;
  if (z < 0.27) return 1.0;  // the series' sum is 1 to double precision below this
  double sum = 0.0, sign = 1.0;
  for (int j = 1; j <= 100; ++j) {
    const double term = std::exp(-2.0 * j * j * z * z);
    sum += sign * term;
    if (term < 1e-16 * sum) break;
    sign = -sign;
  }
  return std::clamp(2.0 * sum, 0.0, 1.0);
}

std::optional<ExponentialFit> fit_exponential(std::vector<double> sample, double min) {
  std::erase_if(sample, [min](double v) { return !(v >= min); });
  if (sample.size() < 2) return std::nullopt;
  std::sort(sample.begin(), sample.end());
  double excess = 0.0;
  for (double v : sample) excess += v - min;
  if (!(excess > 0.0)) return std::nullopt;
  ExponentialFit f;
  f.n = sample.size();
  f.min = min;
  const double n = static_cast<double>(f.n);
  f.rate = n / excess;  // d/d(rate) of sum log(rate exp(-rate (x - min))) = 0
  for (std::size_t i = 0; i < f.n; ++i) {
    const double F = 1.0 - std::exp(-f.rate * (sample[i] - min));
    f.ks_statistic = std::max({f.ks_statistic, static_cast<double>(i + 1) / n - F, F - static_cast<double>(i) / n});
  }
  f.ks_p_value = kolmogorov_smirnov_p_value(f.ks_statistic, f.n);
  return f;
}

AvalancheStats size_statistics(const std::vector<double>& sizes, std::size_t fit_min_size) {
  AvalancheStats s;
  s.count = s.used = sizes.size();
  if (sizes.empty()) return s;
  double sum = 0.0;
  for (double v : sizes) sum += v;
  const double n = static_cast<double>(sizes.size());
  const double mean = sum / n;
  s.mean_size = mean;
  s.clog_probability = 1.0 / mean;
  if (sizes.size() >= 2) {
    double ss = 0.0;
    for (double v : sizes) ss += (v - mean) * (v - mean);
    s.mean_size_stderr = std::sqrt(ss / (n - 1.0) / n);
  }
  s.fit = fit_exponential(sizes, static_cast<double>(fit_min_size));
  return s;
}

double longest_pause(const std::vector<AvalancheRecord>& a) {
  double longest = 0.0;
  for (const AvalancheRecord& r : a) longest = std::max(longest, r.longest_pause);
  return longest;
}

AvalancheStats avalanche_statistics(const std::vector<AvalancheRecord>& a, std::size_t fit_min_size) {
  std::vector<double> sizes;
  for (std::size_t k = 1; k < a.size(); ++k) sizes.push_back(static_cast<double>(a[k].size));
  AvalancheStats s = size_statistics(sizes, fit_min_size);
  s.count = a.size();
  return s;
}

namespace {

/// The avalanche run's side of the discharge (docs/avalanches.md): the refill
/// at each exit, the record and the break of each clog.
struct AvalancheRun {
  const SiloSpec& spec;
  const AvalancheSpec& a;
  AvalancheResult& out;
  const std::function<void(const AvalancheRecord&)>& on_avalanche;
  const SiloGeometry geo{spec.geometry};
  // Its own stream, so that the refill draws nothing from the run's.
  Rng rng{mix_seed(spec.seed, 0x61766C616E636865ULL)};  // "avlanche"
  std::unordered_map<ParticleId, double> radius_of;  // every particle's radius, by id
  double gate_open = 0.0;
  double base = 0.0;  // the settled free surface: refills go in a band above it
  double rmax = 0.0;
  double start = 0.0, last_exit = 0.0;
  std::size_t exits = 0, attempts = 0;
  double mass = 0.0;
  double longest_pause = 0.0;  // of the avalanche running: between its exit events

  AvalancheRun(const SiloSpec& s, const AvalancheSpec& av, AvalancheResult& o,
               const std::function<void(const AvalancheRecord&)>& on)
      : spec(s), a(av), out(o), on_avalanche(on) {}

  void gate_opened(const Simulation& sim) {
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      radius_of[p.id[i]] = p.radius[i];
      base = std::max(base, p.position[i].y + p.radius[i]);
      rmax = std::max(rmax, p.radius[i]);
    }
    gate_open = sim.time();
    start = last_exit = sim.time();
    out.particles_min = out.particles_max = p.size();
  }

  /// A disk of radius r at rest at a random free spot in a band 4 R_max high
  /// above the settled surface; a band with no room after 200 draws is
  /// moved up by 2 R_max (the pile dilates while it flows).
  void put_back(Simulation& sim, double r) {
    const Particles& p = sim.particles();
    for (double lift = 0.0;; lift += 2.0 * rmax) {
      const double y0 = base + r + lift, y1 = y0 + 4.0 * rmax;
      if (y1 + r > geo.height)
        throw std::runtime_error(fmt::format(
            "avalanche refill: no room for a particle above the free surface (y = {:.4g} m) below the silo top "
            "(silo.height = {} m): make the silo taller or sample.count smaller", base, geo.height));
      for (int tries = 0; tries < 200; ++tries) {
        const double y = rng.uniform(y0, y1);
        const double hw = geo.half_width(y) - r;
        const Vec x{rng.uniform(-hw, hw), y};
        if (geo.clearance(x) < r) continue;
        bool free = true;
        for (std::size_t i = 0; i < p.size() && free; ++i) {
          const double dx = p.position[i].x - x.x, dy = p.position[i].y - x.y, s = p.radius[i] + r;
          free = dx * dx + dy * dy >= s * s;
        }
        if (!free) continue;
        const ParticleId id =
            sim.add_particle(x, r, particle_mass(spec.sample, spec.geometry.thickness, r), inertia_factor(spec.sample));
        radius_of[id] = r;
        ++out.reinserted;
        return;
      }
    }
  }

  void exited(Simulation& sim, const std::vector<std::pair<ParticleId, double>>& removed) {
    if (removed.empty()) return;
    const double now = sim.time();
    // A pause is between two exit events of the same avalanche: exits > 0
    // means one exit came since the last record, at last_exit. The first exit
    // after the gate opening or a break (exits == 0) ends no pause.
    if (exits > 0) longest_pause = std::max(longest_pause, now - last_exit);
    for (const auto& [id, m] : removed) {
      ++exits;
      mass += m;
      const double r = radius_of.at(id);
      radius_of.erase(id);
      put_back(sim, r);
    }
    last_exit = now;
  }

  void row(const Simulation& sim) {
    out.particles_min = std::min(out.particles_min, sim.particles().size());
    out.particles_max = std::max(out.particles_max, sim.particles().size());
  }

  /// The clog's record (when something flowed since the last break), then
  /// the break, unless the count is reached.
  bool clogged(Simulation& sim, const ArchInfo& arch) {
    const double now = sim.time();
    std::vector<std::size_t> slots = arch_slots(sim, arch);
    if (exits > 0) {
      AvalancheRecord rec;
      rec.index = out.avalanches.size();
      rec.size = exits;
      rec.mass = mass;
      rec.start = start - gate_open;
      rec.duration = last_exit - start;
      rec.time_to_clog = now - start;
      rec.arch_size = arch.particles.size();
      rec.unclog_attempts = attempts;
      rec.longest_pause = longest_pause;
      if (!slots.empty()) {
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (std::size_t i : slots) {
          lo = std::min(lo, sim.particles().position[i].x - sim.particles().radius[i]);
          hi = std::max(hi, sim.particles().position[i].x + sim.particles().radius[i]);
        }
        rec.arch_span = hi - lo;
      }
      out.avalanches.push_back(rec);
      if (on_avalanche) on_avalanche(rec);
      exits = 0;
      mass = 0.0;
      longest_pause = 0.0;
      attempts = 0;
      if (out.avalanches.size() >= a.count) {
        out.ended_by = "count";
        return false;
      }
    } else {
      ++out.failed_unclogs;  // the last break let nothing out: break again
    }
    // The next avalanche starts at this break; if it lets nothing out, at the next.
    start = now;
    ++attempts;
    if (slots.empty()) slots = outlet_slots(sim);
    if (a.unclog == "kick")
      kick(sim, slots);
    else
      remove_lowest(sim, slots);
    return true;
  }

  std::vector<std::size_t> arch_slots(const Simulation& sim, const ArchInfo& arch) const {
    std::vector<std::size_t> s;
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (std::find(arch.particles.begin(), arch.particles.end(), p.id[i]) != arch.particles.end()) s.push_back(i);
    return s;
  }

  /// No arch found (a clog held by something else than a wall-to-wall
  /// chain): the particles just above the outlet stand in for it.
  std::vector<std::size_t> outlet_slots(const Simulation& sim) const {
    std::vector<std::size_t> s;
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (std::abs(p.position[i].x) < 0.5 * geo.outlet + rmax && p.position[i].y > -rmax &&
          p.position[i].y < 3.0 * rmax)
        s.push_back(i);
    return s;
  }

  /// The arch and every particle within kick_radius of one of its centres
  /// get kick_speed away from a point half an outlet below the outlet's
  /// centre: upward over the outlet, upward and outward at its edges.
  void kick(Simulation& sim, const std::vector<std::size_t>& arch) const {
    Particles& p = sim.particles();
    const Vec src{0.0, -0.5 * geo.outlet};
    for (std::size_t i = 0; i < p.size(); ++i) {
      bool near = false;
      for (std::size_t j : arch) {
        const double dx = p.position[i].x - p.position[j].x, dy = p.position[i].y - p.position[j].y;
        near = near || dx * dx + dy * dy <= a.kick_radius * a.kick_radius;
      }
      if (!near) continue;
      const double dx = p.position[i].x - src.x, dy = p.position[i].y - src.y, d = std::sqrt(dx * dx + dy * dy);
      p.velocity[i] = {a.kick_speed * dx / d, a.kick_speed * dy / d};
      p.angular_velocity[i] = 0.0;
    }
  }

  /// The arch's lowest particle leaves and is put back at the top (not an exit).
  void remove_lowest(Simulation& sim, const std::vector<std::size_t>& arch) {
    if (arch.empty()) return;
    const Particles& p = sim.particles();
    std::size_t low = arch.front();
    for (std::size_t i : arch)
      if (p.position[i].y < p.position[low].y) low = i;
    const ParticleId id = p.id[low];
    const double r = radius_of.at(id);
    sim.remove_if([low](std::size_t i) { return i == low; });
    radius_of.erase(id);
    put_back(sim, r);
  }
};

}  // namespace

SiloResult run_avalanches(const SiloSpec& spec_in, const AvalancheSpec& a, const SiloCallbacks& cb_in,
                          AvalancheResult& out, const std::function<void(const AvalancheRecord&)>& on_avalanche) {
  SiloSpec spec = spec_in;
  spec.discharge.max_time = a.max_time;
  out = AvalancheResult{};
  AvalancheRun run{spec, a, out, on_avalanche};
  SiloCallbacks cb = cb_in;
  cb.checkpoint_every = 0.0;  // the avalanche state is not in a checkpoint
  cb.on_checkpoint = nullptr;
  const auto gate = cb_in.on_gate_open;
  cb.on_gate_open = [&run, gate](const Simulation& sim, const std::vector<Vec>& pts) {
    run.gate_opened(sim);
    if (gate) gate(sim, pts);
  };
  const auto row = cb_in.on_row;
  cb.on_row = [&run, row](const Simulation& sim, const TimeseriesRow& r) {
    if (r.phase == Phase::discharge) run.row(sim);
    if (row) row(sim, r);
  };
  const auto exits = cb_in.on_exits;
  cb.on_exits = [&run, exits](Simulation& sim, const std::vector<std::pair<ParticleId, double>>& e) {
    run.exited(sim, e);
    if (exits) exits(sim, e);
  };
  cb.on_jam = [&run](Simulation& sim, const ArchInfo& arch) { return run.clogged(sim, arch); };
  SiloResult res = run_silo(spec, cb);
  if (out.ended_by.empty()) out.ended_by = "max_time";
  out.quiet_time = spec.jam.quiet_time;
  out.unfinished_size = run.exits;
  out.unfinished_mass = run.mass;
  out.stats = avalanche_statistics(out.avalanches, a.fit_min_size);
  return res;
}

}  // namespace wetsilo
