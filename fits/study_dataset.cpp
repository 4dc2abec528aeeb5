#include "fits/study_dataset.hpp"

#include "common/error.hpp"
#include "fits/surrogate.hpp"

namespace vdvp::fits {

Dataset study_dataset(const results::Store& store, const std::string& study,
                      std::vector<std::string>* warnings) {
  const auto info = store.study(study);  // InputError when absent
  const auto names = surrogate_columns();
  const auto rows = store.select_scalars(study, names);
  Dataset d;
  d.source = store.path() + ": study '" + study + "'";
  d.names = names;
  d.columns.assign(names.size(), {});
  for (const auto& r : rows) {
    for (size_t c = 0; c < names.size(); ++c) d.columns[c].push_back(r.values.at(names[c]));
    d.case_ids.push_back(r.case_id);
    d.row_where.push_back("study '" + study + "' case " + std::to_string(r.case_id) + " (key " +
                          r.key.substr(0, 12) + ")");
  }
  const auto done = info.status_counts.count("done") ? info.status_counts.at("done") : 0;
  if (static_cast<int64_t>(rows.size()) < info.n_cases && warnings != nullptr)
    warnings->push_back("study '" + study + "': " + std::to_string(rows.size()) + " of " +
                        std::to_string(info.n_cases) + " cases usable (" + std::to_string(done) +
                        " done; the others failed, are pending or lack an output)");
  if (rows.empty()) {
    std::string cols;
    for (const auto& n : names) cols += (cols.empty() ? "" : ", ") + n;
    throw InputError(d.source, "no done cases with " + cols);
  }
  return d;
}

}  // namespace vdvp::fits
