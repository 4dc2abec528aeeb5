#include "engine/case.hpp"

#include <algorithm>

namespace vdvp::engine {

double TimeTable::at(double time) const {
  if (t.empty()) return 0;
  if (time <= t.front()) return v.front();
  if (time >= t.back()) return v.back();
  const size_t i = std::upper_bound(t.begin(), t.end(), time) - t.begin();
  const double f = (time - t[i - 1]) / (t[i] - t[i - 1]);
  return v[i - 1] + f * (v[i] - v[i - 1]);
}

}  // namespace vdvp::engine
