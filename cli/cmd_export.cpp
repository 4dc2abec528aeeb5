// vdvp export --db FILE --study NAME --out FILE.csv: one CSV row per case.
#include <cstdio>
#include <fstream>
#include <iostream>

#include "cli/commands.hpp"
#include "results/export.hpp"
#include "results/store.hpp"
#include "common/error.hpp"

namespace vdvp::cli {
namespace {

struct ExportArgs {
  std::string db = "vdvp.db", study, out, status;
  bool no_timing = false;
};

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<ExportArgs>();
  sub.add_option("--db", a->db, "results database")->capture_default_str();
  sub.add_option("--study", a->study, "study name")->required();
  sub.add_option("--out", a->out, "CSV file to write, - for stdout")->required();
  sub.add_option("--status", a->status, "only cases with this status")
      ->check(CLI::IsMember({"pending", "running", "done", "failed"}));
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
    // Write beside the target, then rename: a reader never sees half a file.
    const std::string tmp = a->out + ".tmp";
    {
      std::ofstream f(tmp, std::ios::binary);
      if (!f) throw InputError(a->out, "cannot write the output file");
      results::export_csv(store, a->study, f, eo);
      f.flush();
      if (!f) throw InputError(a->out, "write failed");
    }
    if (std::rename(tmp.c_str(), a->out.c_str()) != 0) {
      std::remove(tmp.c_str());
      throw InputError(a->out, "cannot replace the output file");
    }
    return 0;
  };
}

const Registrar reg{{"export", setup, "export a study's cases (factors, scalars) as CSV"}};

}  // namespace
}  // namespace vdvp::cli
