// vdvp export --db FILE --study NAME --out FILE.csv: one CSV row per case.
#include <cstdio>
#include <fstream>
#include <iostream>

#include "cli/commands.hpp"
#include "common/error.hpp"
#include "results/export.hpp"
#include "results/store.hpp"

namespace vdvp::cli {
namespace {

// FILE.csv -> FILE.units.csv; another name gets ".units.csv" appended.
std::string units_path(const std::string& out) {
  const std::string ext = ".csv";
  if (out.size() > ext.size() && out.compare(out.size() - ext.size(), ext.size(), ext) == 0)
    return out.substr(0, out.size() - ext.size()) + ".units.csv";
  return out + ".units.csv";
}

struct ExportArgs {
  std::string db = "vdvp.db", study, out, status;
  bool no_timing = false;
};

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<ExportArgs>();
  sub.add_option("--db", a->db, "results database")->capture_default_str();
  sub.add_option("--study", a->study, "study name")->required();
  sub.add_option("--out", a->out,
                 "CSV file to write (its units beside it in OUT.units.csv), - for stdout")
      ->required();
  sub.add_option("--status", a->status, "only cases with this status")
      ->check(CLI::IsMember({"pending", "running", "done", "failed", "invalid"}));
  sub.add_flag("--no-timing", a->no_timing,
               "leave out wall_time_s and attempts (then two runs of one study export the same "
               "bytes)");
  return [a]() {
    results::StoreOptions so;
    so.read_only = true;
    const results::Store store(a->db, so);
    results::ExportOptions eo;
    eo.status = a->status;
    eo.timing = !a->no_timing;
    if (a->out == "-") {
      results::export_csv(store, a->study, std::cout, eo);
      return 0;
    }
    store.study(a->study);  // fail before creating the output file
    // Write beside the target, then rename: a reader never sees half a file. The units go
    // to a sidecar (column,unit) so the CSV keeps one header line for pandas.read_csv.
    auto write = [&](const std::string& target, auto&& body) {
      const std::string tmp = target + ".tmp";
      {
        std::ofstream f(tmp, std::ios::binary);
        if (!f) throw InputError(target, "cannot write the output file");
        body(f);
        f.flush();
        if (!f) {
          std::remove(tmp.c_str());
          throw InputError(target, "write failed");
        }
      }
      if (std::rename(tmp.c_str(), target.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw InputError(target, "cannot replace the output file");
      }
    };
    write(a->out, [&](std::ostream& f) { results::export_csv(store, a->study, f, eo); });
    write(units_path(a->out),
          [&](std::ostream& f) { results::export_units_csv(store, a->study, f, eo); });
    return 0;
  };
}

const Registrar reg{{"export", setup, "export a study's cases (factors, scalars) as CSV"}};

}  // namespace
}  // namespace vdvp::cli
