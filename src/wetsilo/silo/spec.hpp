// Everything one silo discharge needs, as plain values (docs/physics.md §4-5).
// Filled and validated by config/silo_config.cpp; the engine never sees TOML.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "wetsilo/contact/models.hpp"
#include "wetsilo/core/vec.hpp"

namespace wetsilo {

struct SiloGeometrySpec {
  double height = 0.5;             ///< H (m), from the outlet line to the top
  double width = 0.25;             ///< W (m)
  double hopper_angle_deg = 60.0;  ///< alpha, hopper wall angle with the horizontal (0: flat bottom)
  double outlet_width = 0.01;      ///< D (m)
  double thickness = 1.0;          ///< out-of-plane thickness (m), for masses and pressures
  friend bool operator==(const SiloGeometrySpec&, const SiloGeometrySpec&) = default;
};

/// A disk read from a state file (e.g. a settled packing from another code).
struct InitialDisk {
  Vec position;
  double radius = 0.0;
  Vec velocity;
  double spin = 0.0;
  friend bool operator==(const InitialDisk&, const InitialDisk&) = default;
};

struct SampleSpec {
  std::size_t count = 1000;
  double radius_min = 1e-3;
  double radius_max = 1e-3;
  double density = 2000.0;
  std::string mass_model = "disk";   ///< disk: rho pi R^2 t, I = m R^2/2; sphere: rho 4/3 pi R^3, I = 2/5 m R^2
  double generation_packing = 0.35;  ///< area fraction of the random loose placement
  double generation_gap = 0.05;      ///< minimum gap between placed disks, as a fraction of radius_min
  /// How a random sample is made (silo/sample.hpp): fall (placed loose at
  /// full size, falls under gravity) | expansion (placed at reduced radii in
  /// the region the sample fills at expansion_porosity, grown in place).
  std::string generation = "fall";
  double expansion_porosity = 0.20;  ///< porosity of the placement region at full radii (docs/physics.md: not the paper's 0.10)
  double expansion_time = 0.15;      ///< s over which the radii grow linearly to their drawn values
  std::string source = "random";     ///< random | file
  std::string file;                  ///< source = file: the state file
  bool file_settled = true;          ///< the file holds a settled packing: open the gate at t = 0
  std::vector<InitialDisk> initial;  ///< source = file: the disks, in id order
  friend bool operator==(const SampleSpec&, const SampleSpec&) = default;
};

struct SettleSpec {
  double min_time = 0.2;             ///< s from the start (filling + settling)
  double max_time = 2.0;             ///< s from the start; past it the run goes on, flagged unsettled
  double ke_per_particle = 1e-10;    ///< J
  double fill_end_ke_ratio = 0.01;   ///< filling ends when KE falls below this fraction of its peak
  friend bool operator==(const SettleSpec&, const SettleSpec&) = default;
};

struct DischargeSpec {
  double max_time = 20.0;       ///< s after the gate opens -> outcome timeout
  double removal_depth = 0.03;  ///< m below the outlet line at which particles are removed
  friend bool operator==(const DischargeSpec&, const DischargeSpec&) = default;
};

struct JamSpec {
  double quiet_time = 0.5;        ///< s with no particle leaving
  double ke_per_particle = 1e-6;  ///< J, the silo must also be this still
  friend bool operator==(const JamSpec&, const JamSpec&) = default;
};

struct ProbeSpec {
  std::size_t count = 10;
  std::string range = "fill";  ///< fill: outlet edge to the settled free surface; wall: whole right wall; custom
  double start = 0.0;          ///< custom: arc length along the right wall from the outlet edge (m)
  double end = 0.0;
  double bin_width = 0.0;      ///< resolution of the force record along the wall (m); 0: radius_min/2
  friend bool operator==(const ProbeSpec&, const ProbeSpec&) = default;
};

struct SiloSpec {
  std::uint64_t seed = 1;
  SiloGeometrySpec geometry;
  SampleSpec sample;
  ContactSpec contact;
  std::string wetting_start = "discharge";  ///< generation | discharge (gate opening)
  /// The sample is made with the dry law (contact's spring-dashpots, no
  /// cohesion) and contact.model takes over at the gate opening, so that
  /// conditions that differ only from the gate on discharge the same sample
  /// (a study's paired samples, docs/physics.md §6). Needs wetting_start =
  /// "discharge" and a law that is dry until wetting.
  bool dry_until_gate = false;
  double dt = 0.0;                          ///< s (resolved)
  double gravity = 9.8;
  double skin = 0.0;  ///< m (resolved)
  int sort_every = 25;
  int threads = 1;  ///< threads inside the simulation (results do not depend on it)
  double max_overlap_fraction = 0.25;
  SettleSpec settle;
  DischargeSpec discharge;
  JamSpec jam;
  ProbeSpec probes;
  double output_interval = 2e-3;  ///< s between timeseries rows
  friend bool operator==(const SiloSpec&, const SiloSpec&) = default;
};

}  // namespace wetsilo
