// vdvp cases --db FILE --study NAME: list a study's cases (or, without --study, the studies).
#include <iostream>

#include "cli/commands.hpp"
#include "results/export.hpp"
#include "results/store.hpp"

namespace vdvp::cli {
namespace {

struct CasesArgs {
  std::string db = "vdvp.db", study, status, format = "table";
};

void list_studies(const results::Store& store) {
  std::cout << "study                          cases  done  failed  invalid  pending  finished\n";
  for (const auto& name : store.study_names()) {
    const auto s = store.study(name);
    char line[256];
    std::snprintf(
        line, sizeof line, "%-30s %5lld %5lld %7lld %8lld %8lld  %s\n", name.c_str(),
        static_cast<long long>(s.n_cases), static_cast<long long>(s.status_counts.at("done")),
        static_cast<long long>(s.status_counts.at("failed")),
        static_cast<long long>(s.status_counts.at("invalid")),
        static_cast<long long>(s.status_counts.at("pending") + s.status_counts.at("running")),
        s.finished_at ? s.finished_at->c_str() : "no");
    std::cout << line;
  }
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<CasesArgs>();
  sub.add_option("--db", a->db, "results database")->capture_default_str();
  sub.add_option("--study", a->study, "study name; without it the studies are listed");
  sub.add_option("--status", a->status,
                 "only cases with this status (invalid: an input error, never retried; warning: "
                 "the cases whose result carries validity warnings, README \"Warnings\")")
      ->check(CLI::IsMember({"pending", "running", "done", "failed", "invalid", "warning"}));
  sub.add_option("--format", a->format, "table, csv or json (array of case objects)")
      ->check(CLI::IsMember({"table", "csv", "json"}))
      ->capture_default_str();
  return [a]() {
    results::StoreOptions so;
    so.read_only = true;
    const results::Store store(a->db, so);
    if (a->study.empty()) {
      list_studies(store);
      return 0;
    }
    results::ExportOptions eo;
    eo.status = a->status;
    if (a->format == "json") {
      std::cout << results::export_json(store, a->study, eo).dump(2) << "\n";
    } else if (a->format == "csv") {
      results::export_csv(store, a->study, std::cout, eo);
    } else {
      const auto s = store.study(a->study);
      std::cout << "study '" << s.name << "': " << s.n_cases << " cases, "
                << s.status_counts.at("done") << " done, " << s.status_counts.at("failed")
                << " failed, " << s.status_counts.at("invalid") << " invalid, "
                << s.status_counts.at("pending") + s.status_counts.at("running") << " not done; "
                << (s.finished_at ? "finished " + *s.finished_at : "unfinished") << "\n";
      results::print_table(store.list_cases(a->study, a->status), std::cout);
    }
    return 0;
  };
}

const Registrar reg{{"cases", setup, "list the cases of a study in a results database"}};

}  // namespace
}  // namespace vdvp::cli
