#pragma once
// Design-of-experiments generators over plain numbers; study.cpp maps them onto cases.
// A point is one value per factor, in factor order. Random designs draw from vdvp::Rng
// (common/random.hpp), so a seed gives the same points on every platform.
#include <cstdint>
#include <string>
#include <vector>

namespace vdvp::studies {

using Points = std::vector<std::vector<double>>;  // points[i][f]: point i, factor f

struct Range {
  double min;
  double max;
};

// count >= 2 equally spaced values from min to max; both ends exact.
std::vector<double> linspace(double min, double max, int64_t count);

// Every combination of the level lists; the first factor varies slowest (nested loops with
// factor 0 outermost), so point index = ((i0 * n1 + i1) * n2 + i2) ...
Points full_factorial(const std::vector<std::vector<double>>& levels);

// Latin hypercube: each factor's range is cut into `samples` equal strata and every stratum
// holds exactly one point. Draw order (fixed, part of the reproducibility contract): for each
// factor in order, a Fisher-Yates shuffle of 0..samples-1 (i from samples-1 down to 1, swap i
// with below(i+1)), then for each point i a jitter U = uniform(); value = min + (max-min) *
// (perm[i] + U) / samples.
Points latin_hypercube(const std::vector<Range>& ranges, int64_t samples, uint64_t seed);

// Independent uniform values, point-major: for each point, for each factor, min + (max-min)*U.
Points uniform_random(const std::vector<Range>& ranges, int64_t samples, uint64_t seed);

// One-at-a-time around `base`: the base point first, then for each factor in order, each of its
// levels with every other factor at its base value. moved[i] is the factor moved in point i
// (-1 for the base point) and level[i] the index of the level used.
struct OneAtATime {
  Points points;
  std::vector<int> moved;
  std::vector<int> level;
};
OneAtATime one_at_a_time(const std::vector<double>& base,
                         const std::vector<std::vector<double>>& levels);

// Points from a CSV file (read by vdvp::read_csv_file, common/csv.hpp): the header names the
// columns (any order; must be exactly `columns`, plus an optional "label" column), one point per
// further row. Blank lines and lines starting with '#' are skipped; numbers are parsed
// locale-independently. Throws vdvp::InputError naming "<path>:<line>" and the column on any
// problem.
struct CsvPoints {
  Points points;                    // in `columns` order
  std::vector<std::string> labels;  // one per point if there is a label column, else empty
};
CsvPoints read_points_csv(const std::string& path, const std::vector<std::string>& columns);

}  // namespace vdvp::studies
