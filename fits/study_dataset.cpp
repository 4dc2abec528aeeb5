#include "fits/study_dataset.hpp"

#include <set>

#include "common/error.hpp"
#include "fits/surrogate.hpp"

namespace vdvp::fits {

namespace {

// The factor columns and outputs the done cases of `study` carry, for a message.
std::string available_columns(const results::Store& store, const std::string& study) {
  std::set<std::string> factors, outputs;
  for (const auto& c : store.list_cases(study, "done")) {
    for (const auto& [n, v] : c.factors) factors.insert(n);
    for (const auto& [n, v] : c.scalars) outputs.insert(n);
  }
  auto join = [](const std::set<std::string>& s) {
    std::string out;
    for (const auto& n : s) out += (out.empty() ? "" : ", ") + n;
    return out.empty() ? std::string("none") : out;
  };
  return "factors: " + join(factors) + "; outputs: " + join(outputs);
}

}  // namespace

Dataset study_dataset(const results::Store& store, const std::string& study,
                      const std::vector<std::string>& names, std::vector<std::string>* warnings) {
  const auto info = store.study(study);  // InputError when absent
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
    // A name no done case has is a typo or a column of another study: say which, and what
    // the study does have.
    if (done > 0)
      for (const auto& n : names)
        if (store.select_scalars(study, {n}).empty())
          throw InputError(d.source, "'" + n +
                                         "' is neither a factor nor an output of any done case (" +
                                         available_columns(store, study) + ")");
    std::string cols;
    for (const auto& n : names) cols += (cols.empty() ? "" : ", ") + n;
    throw InputError(d.source, "no done cases with " + cols);
  }
  return d;
}

Dataset study_dataset(const results::Store& store, const std::string& study,
                      std::vector<std::string>* warnings) {
  return study_dataset(store, study, surrogate_columns(), warnings);
}

}  // namespace vdvp::fits
