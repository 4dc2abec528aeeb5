#pragma once
// The definition of one pump: geometry, ports, oil, port/line volumes and the adjustment system.
// Plain data in SI; engine/io/pump_io.hpp is the one place that reads the engineering-unit JSON.
#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "engine/adjustment.hpp"
#include "engine/area_table.hpp"
#include "engine/geometry.hpp"
#include "engine/oil.hpp"
#include "engine/port_plate.hpp"

namespace vdvp::engine {

inline constexpr double kAtmosphere = 1.01325e5;  // Pa; gauge pressures are relative to this

struct FlowOptions {
  double discharge_coefficient = 0.6;  // alpha_D of (3.19-3.20)
  double tanh_scale = 1.0;             // Pa: the text's tanh(dp) smooths the sign over ~1 Pa
  double p_floor = 0.3e5;              // Sec. 5.3 lower bound on DC pressure [Pa abs]
  double floor_band = 0.02e5;          // width over which the floor source fades out [Pa]
};

struct PortsAndLines {
  double V_HP = 10e-6;       // delivery port volume (3.23) [m^3]
  double V_LP = 20e-6;       // suction port volume (3.26) [m^3]
  double A_load = 80e-6;     // outlet orifice (3.24) [m^2]
  double A_filter = 400e-6;  // suction filter orifice (3.27) [m^2]
  double p_tank = kAtmosphere;
};

// The operating range the pump is stated for (a datasheet's or the text's), in the units of the
// case keys (speed_rpm, p_out_bar, displacement_fraction, temperature_C, air_fraction). It does
// not change a result; outside it a result carries an operating_range warning.
struct OperatingRange {
  std::vector<std::pair<std::string, std::array<double, 2>>> limits;  // key -> [lo, hi]
};

struct Pump {
  std::string name;
  PumpGeometry geometry;
  PortPlate ports;
  bool has_port_plate = true;
  std::shared_ptr<const AreaTable> area_file;  // set when areas come from a CSV instead
  std::shared_ptr<const OilModel> oil;
  FlowOptions flow;
  PortsAndLines lines;
  AdjustmentSystem adjustment;
  OperatingRange operating_range;  // optional "operating_range" of the pump file
  // The definition it was read from as canonical text: pumps with equal fingerprints share
  // lookup tables.
  std::string fingerprint;
};

// Reading a pump file: engine/io/pump_io.hpp.

// Displacement levels (fractions of beta_max) at which generated area files are tabulated
// (Sec. 3.6).
inline const std::vector<double> kAreaLevels = {0.2, 0.5, 1.0};

}  // namespace vdvp::engine
