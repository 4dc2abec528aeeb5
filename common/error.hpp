#pragma once
// Error kinds shared by every layer. A bug asserts; bad input throws InputError naming where;
// a numerical method that fails throws SolverError with the state it failed in.
#include <stdexcept>
#include <string>

namespace vdvp {

// Bad input: the message names the file, the key (or line) and what was expected. Exit code 2.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& where, const std::string& what)
      : std::runtime_error(where.empty() ? what : where + ": " + what), where_(where) {}
  const std::string& where() const { return where_; }

 private:
  std::string where_;
};

// A solver or run failure (integrator gave up, non-finite state). Exit code 3.
class SolverError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace exit_code {
inline constexpr int ok = 0;
inline constexpr int other = 1;
inline constexpr int bad_input = 2;
inline constexpr int solver_failure = 3;
inline constexpr int warnings = 4;  // a result with validity warnings under --strict
}  // namespace exit_code

}  // namespace vdvp
