// Wall-pressure probes on the right wall (paper 3.1, Fig. 5; docs/physics.md §5).
//
// The normal forces of the right wall's contacts are summed every step into
// fine bins along the wall (arc length from the outlet edge). The probes --
// `count` equal parts of a range of the wall, point 1 at the bottom -- are
// fixed when the gate opens, because the default range ends at the settled
// free surface; rows recorded before that keep their fine bins and are
// converted then. A probe's pressure over a row is the time average of the
// summed force divided by the part's length times the thickness. Part edges
// snap to the bin edges; the lengths used are the snapped ones.
#pragma once

#include <cstddef>
#include <vector>

#include "wetsilo/core/binary_io.hpp"
#include "wetsilo/silo/geometry.hpp"
#include "wetsilo/sim/simulation.hpp"

namespace wetsilo {

class ProbeRecorder {
 public:
  ProbeRecorder(const SiloGeometry& g, double bin_width, double thickness);

  /// Adds this step's right-wall contact forces.
  void accumulate(const Simulation& sim);
  /// Closes the current interval: returns the pressures (Pa) if the probes
  /// are defined, else keeps the bins for later and returns an empty vector.
  std::vector<double> close_interval();
  /// Fixes the probes over [s0, s1] (arc length, m) and converts the kept
  /// intervals, returned in order.
  std::vector<std::vector<double>> define(double s0, double s1, std::size_t count);

  [[nodiscard]] bool defined() const { return !edges_.empty(); }
  /// Probe k's centre point on the wall.
  [[nodiscard]] Vec probe_point(std::size_t k) const;
  [[nodiscard]] double probe_start(std::size_t k) const { return static_cast<double>(edges_[k]) * bin_; }
  [[nodiscard]] double probe_end(std::size_t k) const { return static_cast<double>(edges_[k + 1]) * bin_; }

  /// The recording state, bit exact (checkpoints).
  void save_state(BinaryWriter& w) const;
  void load_state(BinaryReader& r);

 private:
  std::vector<double> pressures(const std::vector<double>& sums, std::size_t steps) const;

  const SiloGeometry& g_;
  double bin_ = 0.0, thickness_ = 1.0;
  std::vector<double> sum_;  ///< this interval's force sums per bin
  std::size_t steps_ = 0;
  std::vector<std::vector<double>> kept_;
  std::vector<std::size_t> kept_steps_;
  std::vector<std::size_t> edges_;  ///< bin index of each probe edge (count + 1)
};

}  // namespace wetsilo
