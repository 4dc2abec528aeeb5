#include "studies/design.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/csv.hpp"
#include "common/error.hpp"
#include "common/random.hpp"

namespace vdvp::studies {
std::vector<double> linspace(double min, double max, int64_t count) {
  std::vector<double> out(static_cast<size_t>(count));
  for (int64_t k = 0; k < count; ++k) out[k] = min + (max - min) * k / (count - 1);
  out.back() = max;
  return out;
}

Points full_factorial(const std::vector<std::vector<double>>& levels) {
  size_t total = 1;
  for (const auto& l : levels) total *= l.size();
  Points points;
  points.reserve(total);
  std::vector<size_t> idx(levels.size(), 0);
  for (size_t p = 0; p < total; ++p) {
    std::vector<double> point(levels.size());
    for (size_t f = 0; f < levels.size(); ++f) point[f] = levels[f][idx[f]];
    points.push_back(std::move(point));
    // Odometer with the last factor as the fastest digit.
    for (size_t f = levels.size(); f-- > 0;) {
      if (++idx[f] < levels[f].size()) break;
      idx[f] = 0;
    }
  }
  return points;
}

Points latin_hypercube(const std::vector<Range>& ranges, int64_t samples, uint64_t seed) {
  Rng rng(seed);
  const auto n = static_cast<size_t>(samples);
  Points points(n, std::vector<double>(ranges.size()));
  std::vector<uint64_t> perm(n);
  for (size_t f = 0; f < ranges.size(); ++f) {
    std::iota(perm.begin(), perm.end(), uint64_t{0});
    for (size_t i = n - 1; i > 0; --i) std::swap(perm[i], perm[rng.below(i + 1)]);
    const double width = ranges[f].max - ranges[f].min;
    for (size_t i = 0; i < n; ++i) {
      double u = (static_cast<double>(perm[i]) + rng.uniform()) / static_cast<double>(n);
      // perm + U can round up to perm + 1; keep the point inside its stratum.
      const double upper = static_cast<double>(perm[i] + 1) / static_cast<double>(n);
      if (u >= upper) u = std::nextafter(upper, 0.0);
      points[i][f] = ranges[f].min + width * u;
    }
  }
  return points;
}

Points uniform_random(const std::vector<Range>& ranges, int64_t samples, uint64_t seed) {
  Rng rng(seed);
  Points points(static_cast<size_t>(samples), std::vector<double>(ranges.size()));
  for (auto& point : points) {
    for (size_t f = 0; f < ranges.size(); ++f) {
      point[f] = ranges[f].min + (ranges[f].max - ranges[f].min) * rng.uniform();
    }
  }
  return points;
}

OneAtATime one_at_a_time(const std::vector<double>& base,
                         const std::vector<std::vector<double>>& levels) {
  OneAtATime out;
  out.points.push_back(base);
  out.moved.push_back(-1);
  out.level.push_back(-1);
  for (size_t f = 0; f < levels.size(); ++f) {
    for (size_t l = 0; l < levels[f].size(); ++l) {
      std::vector<double> point = base;
      point[f] = levels[f][l];
      out.points.push_back(std::move(point));
      out.moved.push_back(static_cast<int>(f));
      out.level.push_back(static_cast<int>(l));
    }
  }
  return out;
}

CsvPoints read_points_csv(const std::string& path, const std::vector<std::string>& columns) {
  // Field counts are checked here, in this file's words, against the header.
  const CsvTable table = read_csv_file(path, "points file", {.refuse_ragged = false});
  const std::string header_where = path + ":" + std::to_string(table.header_line);
  std::vector<int> position;  // CSV field index -> factor index; -1 = label column
  for (const std::string& name : table.header) {
    if (name == "label") {
      position.push_back(-1);
      continue;
    }
    const auto it = std::find(columns.begin(), columns.end(), name);
    if (it == columns.end()) {
      std::string allowed;
      for (const auto& c : columns) allowed += (allowed.empty() ? "" : ", ") + c;
      throw InputError(header_where, "column \"" + name +
                                         "\" is not a factor column; factor columns: " + allowed +
                                         " (and optionally label)");
    }
    position.push_back(static_cast<int>(it - columns.begin()));
  }
  for (const auto& c : columns)
    if (table.find(c) < 0) throw InputError(header_where, "header has no column \"" + c + "\"");
  const bool labelled = table.find("label") >= 0;

  CsvPoints out;
  for (const CsvRow& row : table.rows) {
    if (row.fields.size() != position.size())
      throw InputError(table.where(row), std::to_string(row.fields.size()) +
                                             " fields, but the header has " +
                                             std::to_string(position.size()));
    std::vector<double> point(columns.size());
    std::string label;
    for (size_t k = 0; k < row.fields.size(); ++k) {
      if (position[k] < 0)
        label = row.fields[k];
      else
        point[position[k]] = csv_number(table, row, k);
    }
    out.points.push_back(std::move(point));
    if (labelled) out.labels.push_back(label);
  }
  if (out.points.empty()) throw InputError(path, "points file has a header but no points");
  return out;
}

}  // namespace vdvp::studies
