// vdvp report --db FILE --out DIR: the HTML report of a results database (figures by matplotlib,
// python/vdvp_report/report.py), with the control systems' analyses run by this binary.
#include <cmath>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/run_python.hpp"
#include "common/error.hpp"

namespace vdvp::cli {
namespace {

struct ReportArgs {
  std::string db, out, study, cycle, sizing;
  double duty_from = NAN, duty_to = NAN;
  bool no_control = false;
};

std::string number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<ReportArgs>();
  sub.add_option("--db", a->db, "results database (vdvp sweep, vdvp fit surrogate)")->required();
  sub.add_option("--out", a->out,
                 "directory for index.html, its PNG figures and figures.json (the manifest: "
                 "file, pixel size, axis labels per figure)")
      ->required();
  sub.add_option("--study", a->study, "only this study's model figures and cases (default: all)");
  sub.add_option("--cycle", a->cycle,
                 "duty cycle CSV for the control-system figures (default: the shipped "
                 "studies/cycles/transmission.csv)");
  sub.add_option("--duty-from", a->duty_from, "start the duty runs at this cycle time [s]");
  sub.add_option("--duty-to", a->duty_to, "end the duty runs at this cycle time [s]");
  sub.add_option("--sizing", a->sizing,
                 "directory with valve-sizing trade-off CSVs (vdvp size-valve); without it the "
                 "section is left out with a note");
  sub.add_flag("--no-control", a->no_control,
               "leave out the control-system sections (baseline analysis, duty cycle, sizing, "
               "schedules)");
  return [a]() {
    std::vector<std::string> args = {"report", "--db", a->db, "--out", a->out};
    if (!a->study.empty()) args.insert(args.end(), {"--study", a->study});
    if (!a->cycle.empty()) args.insert(args.end(), {"--cycle", a->cycle});
    if (!a->sizing.empty()) args.insert(args.end(), {"--sizing", a->sizing});
    for (auto [name, v] : {std::pair{"--duty-from", a->duty_from}, {"--duty-to", a->duty_to}}) {
      if (std::isnan(v)) continue;
      if (!std::isfinite(v) || v < 0)
        throw InputError(name, "a cycle time in s >= 0 was expected, got " + number(v));
      args.insert(args.end(), {name, number(v)});
    }
    if (a->no_control) args.emplace_back("--no-control");
    return run_vdvp_report(args);
  };
}

const Registrar reg{{"report", setup,
                     "write an HTML report of a results database: pressure profiles, surrogate "
                     "parity, Bode and duty-cycle figures, failed cases, provenance"}};

}  // namespace
}  // namespace vdvp::cli
