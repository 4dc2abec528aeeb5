#include "control/full_plant.hpp"

#include "engine/full_model.hpp"

namespace vdvp::control {

PlantSignals add_full_plant(engine::SystemBuilder& b, const engine::Case& c,
                            std::shared_ptr<const engine::GeometryTables> geo,
                            std::shared_ptr<const engine::AreaTable> areas, const PlantInputs& in,
                            std::optional<PivotLeakage> pivot) {
  using engine::LoadCoefficients;
  using engine::ShaftSpeed;
  using engine::StatorMode;
  engine::Case pc = c;
  if (pivot) {  // the system's pivot, not the pump file's (header)
    auto pump = std::make_shared<engine::Pump>(*c.pump);
    pump->adjustment.leakage.pivot_enabled = *pivot == PivotLeakage::kGrooved;
    pc.pump = std::move(pump);
  }
  engine::add_pump(b, pc, engine::case_fluid(pc), std::move(geo), std::move(areas),
                   {StatorMode::Kind::kFreeFlow, ShaftSpeed::kInput, LoadCoefficients::kInputs});
  b.connect(in.omega, "dc.omega");
  b.connect(in.load_a, "outlet.load_a");
  b.connect(in.load_b, "outlet.load_b");
  PlantSignals s;
  s.beta = "stator.beta";
  s.beta_dot = "stator.beta_dot";
  s.p_a_gauge = "outlet.p_a_gauge";
  s.p_d_gauge = "chambers.p_d_gauge";
  s.q_a = "outlet.q_a";
  s.m1_star = "stator.m_1";  // (3.82), engine sign: positive increases beta
  s.k_mix_d = "chambers.k_mix_d";
  s.v_d = "chambers.v_d";
  s.q_d_input = "chambers.q_d";
  return s;
}

}  // namespace vdvp::control
