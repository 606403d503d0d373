#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace wetsilo::app {

struct BridgeOptions {
  double radius = 0.0;
  double radius2 = -1.0;
  std::string equivalent = "arithmetic";
  double surface_tension = 0.0728;
  double contact_angle_deg = 0.0;
  double half_angle_deg = -1.0;
  double volume = -1.0;
  double rupture_distance = -1.0;
};

CLI::App* add_bridge_command(CLI::App& app, BridgeOptions& o);
int bridge_command(const BridgeOptions& o);

}  // namespace wetsilo::app
