#include "wetsilo/silo/probes.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace wetsilo {

ProbeRecorder::ProbeRecorder(const SiloGeometry& g, double bin_width, double thickness)
    : g_(g), bin_(bin_width), thickness_(thickness) {
  sum_.assign(static_cast<std::size_t>(std::ceil(g.right_wall_length() / bin_)) + 1, 0.0);
}

void ProbeRecorder::accumulate(const Simulation& sim) {
  const ContactList& wl = sim.wall_contacts();
  const WallLoads& loads = sim.wall_loads();
  for (std::size_t k = 0; k < wl.size(); ++k) {
    const std::uint32_t w = wl.partner[k];
    if (w != SiloGeometry::kRightHopper && w != SiloGeometry::kRightVertical) continue;
    const double fn = loads.normal_force[k];
    if (fn == 0.0) continue;
    const auto b = static_cast<std::size_t>(g_.arc_length_of(loads.point[k]) / bin_);
    sum_[std::min(b, sum_.size() - 1)] += fn;
  }
  ++steps_;
}

std::vector<double> ProbeRecorder::pressures(const std::vector<double>& sums, std::size_t steps) const {
  std::vector<double> p(edges_.size() - 1, 0.0);
  if (steps == 0) return p;
  for (std::size_t k = 0; k + 1 < edges_.size(); ++k) {
    double f = 0.0;
    for (std::size_t b = edges_[k]; b < edges_[k + 1]; ++b) f += sums[b];
    const double length = static_cast<double>(edges_[k + 1] - edges_[k]) * bin_;
    p[k] = f / static_cast<double>(steps) / (length * thickness_);
  }
  return p;
}

std::vector<double> ProbeRecorder::close_interval() {
  std::vector<double> out;
  if (defined())
    out = pressures(sum_, steps_);
  else {
    kept_.push_back(sum_);
    kept_steps_.push_back(steps_);
  }
  std::fill(sum_.begin(), sum_.end(), 0.0);
  steps_ = 0;
  return out;
}

std::vector<std::vector<double>> ProbeRecorder::define(double s0, double s1, std::size_t count) {
  const double nb = static_cast<double>(sum_.size());
  const double n = static_cast<double>(count);
  double b0 = std::clamp(std::round(s0 / bin_), 0.0, nb);
  double b1 = std::clamp(std::round(s1 / bin_), 0.0, nb);
  if (b1 - b0 < n) {  // at least one bin per probe
    b1 = std::min(b0 + n, nb);
    b0 = std::max(b1 - n, 0.0);
  }
  edges_.resize(count + 1);
  for (std::size_t k = 0; k <= count; ++k)
    edges_[k] = static_cast<std::size_t>(
        std::round(b0 + (b1 - b0) * static_cast<double>(k) / static_cast<double>(count)));
  std::vector<std::vector<double>> out;
  for (std::size_t r = 0; r < kept_.size(); ++r) out.push_back(pressures(kept_[r], kept_steps_[r]));
  kept_.clear();
  kept_steps_.clear();
  return out;
}

Vec ProbeRecorder::probe_point(std::size_t k) const {
  return g_.right_wall_point(0.5 * (probe_start(k) + probe_end(k)));
}

void ProbeRecorder::save_state(BinaryWriter& w) const {
  w.put_vector(sum_);
  w.put<std::uint64_t>(steps_);
  w.put<std::uint64_t>(kept_.size());
  for (const auto& k : kept_) w.put_vector(k);
  w.put_vector(kept_steps_);
  w.put_vector(edges_);
}

void ProbeRecorder::load_state(BinaryReader& r) {
  const std::size_t bins = sum_.size();
  r.get_vector(sum_);
  steps_ = static_cast<std::size_t>(r.get<std::uint64_t>());
  kept_.clear();
  const auto nk = r.get<std::uint64_t>();
  for (std::uint64_t i = 0; i < nk; ++i) {
    kept_.emplace_back();
    r.get_vector(kept_.back());
    if (kept_.back().size() != bins) throw std::runtime_error("checkpoint: probe bins differ from the config's");
  }
  r.get_vector(kept_steps_);
  r.get_vector(edges_);
  if (sum_.size() != bins || kept_steps_.size() != kept_.size())
    throw std::runtime_error("checkpoint: probe bins differ from the config's");
  for (std::size_t e : edges_)
    if (e > bins) throw std::runtime_error("checkpoint: probe edges out of range");
}

}  // namespace wetsilo
