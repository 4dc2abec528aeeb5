#pragma once
// The real evaluator: one design point -> one full-model simulation -> a CaseOutcome.
#include <string>

#include "engine/case.hpp"
#include "engine/simulate.hpp"
#include "studies/outcome.hpp"

namespace vdvp::studies {

// Thread-safe; lookup tables come from engine::TableCache::process(), so every case of a pump
// shares them. With record_profiles the last revolution is returned as a profile named
// "revolution".
Evaluator engine_evaluator(bool record_profiles = false);
// Part of every case key: bump engine::kModelVersion when results of the same input change.
std::string model_version();
// The profile of a result, in the layout of `vdvp simulate --profile`.
Profile revolution_profile(const engine::Case& c, const engine::SimulationResult& r);

}  // namespace vdvp::studies
