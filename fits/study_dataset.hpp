#pragma once
// A study's stored runs as a fit Dataset: the named columns (factor columns or scalar outputs;
// by default the surrogate columns speed_rpm, p_out_bar, beta_deg and the three responses) of its
// done cases, each row naming its study and case.
#include <string>
#include <vector>

#include "fits/dataset.hpp"
#include "results/store.hpp"

namespace vdvp::fits {

// The done cases of `study` that have every one of `columns`, in design order. When some cases
// are unusable (failed, pending, or lacking an output) a "N of M cases usable" note goes to
// `warnings`. Throws InputError when the study is absent, when a column is neither a factor
// nor an output of any done case (naming it and the study's columns), or when no case is usable.
Dataset study_dataset(const results::Store& store, const std::string& study,
                      const std::vector<std::string>& columns, std::vector<std::string>* warnings);
// The same over surrogate_columns() (the 8.17-8.19 fits).
Dataset study_dataset(const results::Store& store, const std::string& study,
                      std::vector<std::string>* warnings);

}  // namespace vdvp::fits
