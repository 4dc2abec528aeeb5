// vdvp plot KIND --out FILE.png|.svg: one figure (matplotlib, python/vdvp_report/plot.py) from a
// CSV vdvp wrote or from a case in the database.
#include "cli/commands.hpp"
#include "cli/run_python.hpp"

namespace vdvp::cli {
namespace {

struct PlotArgs {
  std::string kind, out, csv, db, study;
  int case_index = -1;
};

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<PlotArgs>();
  sub.add_option("KIND", a->kind,
                 "pressure | moment | flow (a simulate --profile/--timeseries CSV or a database "
                 "case), bode (analyze --bode CSV, or run it), duty (a duty --timeseries CSV), "
                 "parity (the database's surrogate fit), schedules")
      ->required()
      ->check(CLI::IsMember({"pressure", "moment", "flow", "bode", "duty", "parity", "schedules"}));
  sub.add_option("--out", a->out, "figure file, .png or .svg")->required();
  sub.add_option("--csv", a->csv, "the CSV to draw");
  sub.add_option("--db", a->db, "results database");
  sub.add_option("--study", a->study, "study name (with --db and --case)");
  sub.add_option("--case", a->case_index, "case index in the study (with --db and --study)")
      ->check(CLI::NonNegativeNumber);
  return [a]() {
    std::vector<std::string> args = {"plot", a->kind, "--out", a->out};
    if (!a->csv.empty()) args.insert(args.end(), {"--csv", a->csv});
    if (!a->db.empty()) args.insert(args.end(), {"--db", a->db});
    if (!a->study.empty()) args.insert(args.end(), {"--study", a->study});
    if (a->case_index >= 0) args.insert(args.end(), {"--case", std::to_string(a->case_index)});
    return run_vdvp_report(args);
  };
}

const Registrar reg{
    {"plot", setup, "draw one figure (PNG or SVG) from a simulate/duty CSV or a database case"}};

}  // namespace
}  // namespace vdvp::cli
