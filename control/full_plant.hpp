#pragma once
// The full model of Ch. 3 and 6 as the plant of a control system over a duty cycle: the
// displacement chambers turning at the cycle's speed (shaft angle a state, phi' = omega), a free
// stator (6.1-6.2), the control and spring chambers (6.8-6.19) fed by the valve's flow into D,
// and the cycle's load p = a Q^2 + b Q behind the load orifice (through the case's outlet line
// and relief valve when it has one). The same wiring as engine::FullPumpModel (engine::add_pump).
//
// The pivot: the pump file's leakage model has the grooved pivot's Q_SE,D (6.14-6.16) into the
// spring chamber unless it disables it. A system's plant options choose the pivot for both plants
// (PlantOptions::pivot: the solid pin of Ch. 8, L1664, or the grooved one of today's pump), so
// `pivot` overrides the pump's setting: solid = no Q_SE,D, as the simplified plant's solid pivot.
#include <memory>
#include <optional>

#include "control/plant.hpp"
#include "control/simplified_plant.hpp"
#include "engine/area_table.hpp"
#include "engine/case.hpp"
#include "engine/geometry_tables.hpp"
#include "engine/system.hpp"

namespace vdvp::control {

// Adds the plant's components (named dc, stator, chambers, outlet) for case c to b: the initial
// stator angle is c.op.beta, the initial control pressure c.stator.p_D0, oil, air, temperature,
// pump and outlet line from c; c.op's speed and outlet pressure and c.stator's mode and drive are
// not used. Connects dc.omega, outlet.load_a and outlet.load_b to the signals named in `in`
// (in.q_demand is not read: this plant takes the cycle's load as a, b). `pivot`: nullopt keeps the
// pump's own leakage model, else it is set as above. Returns the plant's signal names; the caller
// must connect the valve's flow into D to the returned q_d_input.
PlantSignals add_full_plant(engine::SystemBuilder& b, const engine::Case& c,
                            std::shared_ptr<const engine::GeometryTables> geo,
                            std::shared_ptr<const engine::AreaTable> areas, const PlantInputs& in,
                            std::optional<PivotLeakage> pivot = std::nullopt);

}  // namespace vdvp::control
