#include "studies/synthetic.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "common/error.hpp"

namespace vdvp::studies {
namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

double env_number(const char* name, double fallback) {
  const std::string v = env(name);
  if (v.empty()) return fallback;
  try {
    size_t used = 0;
    const double x = std::stod(v, &used);
    if (used == v.size()) return x;
  } catch (const std::exception&) {
  }
  throw InputError(name, "'" + v + "' is not a number");
}

}  // namespace

bool SyntheticOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(sleep_ms >= 0)) return fail("sleep_ms must be >= 0");
  if (fail_every < 0) return fail("fail_every must be >= 0");
  if (fail_kind != "solver" && fail_kind != "input" && fail_kind != "other" &&
      fail_kind != "status")
    return fail("fail_kind must be solver, input, other or status");
  return true;
}

Evaluator synthetic_evaluator(const SyntheticOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("SyntheticOptions", why);
  return [options](const DesignPoint& p) {
    if (options.sleep_ms > 0) {
      const double ms = options.sleep_ms * (p.index % 4 == 3 ? 4.0 : 1.0);
      std::this_thread::sleep_for(std::chrono::microseconds(static_cast<int64_t>(ms * 1000)));
    }
    if (options.fail_every > 0 && p.index % options.fail_every == options.fail_every - 1) {
      const std::string msg = "synthetic failure at design point " + std::to_string(p.index);
      if (options.fail_kind == "solver") throw SolverError(msg);
      if (options.fail_kind == "input") throw InputError("synthetic", msg);
      if (options.fail_kind == "other") throw std::runtime_error(msg);
      CaseOutcome failed;
      failed.status = "failed";
      failed.exit_class = "solver_failure";
      failed.error = msg;
      return failed;
    }
    double sum = 0, prod = 1, sn = 0;
    for (size_t i = 0; i < p.factors.size(); ++i) {
      const double v = p.factors[i].second;
      sum += static_cast<double>(i + 1) * v;
      prod *= 1.0 + v / 1000.0;
      sn += std::sin(v);
    }
    CaseOutcome o;
    o.solver = {
        {"steps", 100 + p.index % 7}, {"rhs_evals", 250}, {"jac_evals", 3}, {"failures", 0}};
    o.scalars = {{"syn_sum", sum},
                 {"syn_prod", prod},
                 {"syn_sin", sn},
                 {"syn_n", static_cast<double>(p.factors.size())}};
    if (options.profiles) {
      Profile pr;
      pr.name = "synthetic";
      pr.columns = {"a", "b"};
      for (int k = 0; k < 36; ++k) {
        const double phi = 10.0 * k;
        pr.phi_deg.push_back(phi);
        pr.values.push_back(sum * std::sin(phi * M_PI / 180));
        pr.values.push_back(prod * std::cos(phi * M_PI / 180));
      }
      o.profiles.push_back(std::move(pr));
    }
    return o;
  };
}

bool synthetic_requested() { return env("VDVP_TEST_EVALUATOR") == "synthetic"; }

SyntheticOptions synthetic_options_from_env() {
  SyntheticOptions o;
  o.sleep_ms = env_number("VDVP_TEST_SLEEP_MS", 0);
  o.fail_every = static_cast<int64_t>(env_number("VDVP_TEST_FAIL_EVERY", 0));
  if (!env("VDVP_TEST_FAIL_KIND").empty()) o.fail_kind = env("VDVP_TEST_FAIL_KIND");
  o.profiles = env_number("VDVP_TEST_PROFILES", 0) != 0;
  std::string why;
  if (!o.IsValid(&why)) throw InputError("VDVP_TEST_*", why);
  return o;
}

}  // namespace vdvp::studies
