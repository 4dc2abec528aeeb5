#include "studies/design.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>

#include "common/error.hpp"

namespace vdvp::studies {
namespace {

constexpr uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

std::string trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

Rng::Rng(uint64_t seed) {
  for (uint64_t& s : s_) s = splitmix64(seed);
}

uint64_t Rng::next() {
  const uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

uint64_t Rng::below(uint64_t n) {
  // Reject the lowest 2^64 mod n outputs so every residue is equally likely.
  const uint64_t threshold = (0 - n) % n;
  while (true) {
    const uint64_t r = next();
    if (r >= threshold) return r % n;
  }
}

std::vector<double> linspace(double min, double max, int count) {
  std::vector<double> out(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) out[k] = min + (max - min) * k / (count - 1);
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
  std::ifstream in(path);
  if (!in) throw InputError(path, "cannot open points file");
  CsvPoints out;
  std::vector<int> position;  // CSV field index -> factor index; -1 = label column
  std::string line;
  int line_no = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> fields = split_fields(t);
    if (!have_header) {
      have_header = true;
      std::map<std::string, int> seen;
      for (const std::string& name : fields) {
        if (seen.count(name)) throw InputError(where, "column \"" + name + "\" given twice");
        seen[name] = 1;
        if (name == "label") {
          position.push_back(-1);
          continue;
        }
        const auto it = std::find(columns.begin(), columns.end(), name);
        if (it == columns.end()) {
          std::string allowed;
          for (const auto& c : columns) allowed += (allowed.empty() ? "" : ", ") + c;
          throw InputError(where, "column \"" + name +
                                      "\" is not a factor column; factor columns: " + allowed +
                                      " (and optionally label)");
        }
        position.push_back(static_cast<int>(it - columns.begin()));
      }
      for (const auto& c : columns) {
        if (!seen.count(c)) throw InputError(where, "header has no column \"" + c + "\"");
      }
      continue;
    }
    if (fields.size() != position.size()) {
      throw InputError(where, std::to_string(fields.size()) + " fields, but the header has " +
                                  std::to_string(position.size()));
    }
    std::vector<double> point(columns.size());
    std::string label;
    for (size_t k = 0; k < fields.size(); ++k) {
      if (position[k] < 0) {
        label = fields[k];
        continue;
      }
      const std::string& s = fields[k];
      double v = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) {
        throw InputError(
            where, "column \"" + columns[position[k]] + "\": \"" + s + "\" is not a finite number");
      }
      point[position[k]] = v;
    }
    out.points.push_back(std::move(point));
    if (std::count(position.begin(), position.end(), -1) > 0) out.labels.push_back(label);
  }
  if (!have_header) throw InputError(path, "points file is empty (expected a header line)");
  if (out.points.empty()) throw InputError(path, "points file has a header but no points");
  return out;
}

}  // namespace vdvp::studies
