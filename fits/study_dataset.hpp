#pragma once
// A study's stored runs as a fit Dataset: the surrogate columns (speed_rpm, p_out_bar,
// beta_deg and the three responses) of its done cases, each row naming its study and case.
#include <string>
#include <vector>

#include "fits/dataset.hpp"
#include "results/store.hpp"

namespace vdvp::fits {

// The done cases of `study` that have every column of surrogate_columns(), in design order.
// When some cases are unusable (failed, pending, or lacking an output) a "N of M cases usable"
// note goes to `warnings`. Throws InputError when the study is absent or no case is usable.
Dataset study_dataset(const results::Store& store, const std::string& study,
                      std::vector<std::string>* warnings);

}  // namespace vdvp::fits
