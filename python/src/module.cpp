// vdvp._core: the C++ side of the vdvp Python module. Thin, like cli/: every result comes from
// the functions the CLI calls (summary_json and sample_row of studies/sim_output, export_csv and
// export_json of results/export, the store's decoded profiles, engine/io's surrogate files,
// control's run_duty), so a script and the command line see the same numbers. JSON crosses as
// text (the Python side parses it), arrays as numpy arrays. The Python API is python/vdvp/.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "common/error.hpp"
#include "common/json.hpp"
#include "control/duty_run.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "control/io/system_io.hpp"
#include "engine/case.hpp"
#include "engine/io/case_io.hpp"
#include "engine/io/surrogate_io.hpp"
#include "engine/simulate.hpp"
#include "fits/dataset.hpp"
#include "fits/polynomial.hpp"
#include "results/export.hpp"
#include "results/provenance.hpp"
#include "results/store.hpp"
#include "studies/sim_output.hpp"

namespace py = pybind11;

namespace vdvp::python {
namespace {

// Named columns as (names, 2-D array rows x columns), the shape every table crosses in.
using Table = std::pair<std::vector<std::string>, py::array_t<double>>;

// A rows x cols array of doubles.
py::array_t<double> matrix(std::size_t rows, std::size_t cols) {
  return py::array_t<double>(
      std::vector<py::ssize_t>{static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)});
}

py::array_t<double> to_array(const std::vector<std::vector<double>>& rows, std::size_t n_cols) {
  py::array_t<double> a = matrix(rows.size(), n_cols);
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t k = 0; k < n_cols; ++k) m(i, k) = rows[i][k];
  return a;
}

// ---- simulate ------------------------------------------------------------------------------

engine::Case case_from(const std::string& path, const std::string& json_text,
                       const std::string& base_dir) {
  if (!path.empty()) return engine::load_case(path);
  return engine::parse_case(parse_json_text(json_text, "<dict>"), "<dict>", base_dir);
}

// The summary JSON of `vdvp simulate --json` and, when asked, the profile of the last
// revolution with the columns of `vdvp simulate --profile`.
py::tuple simulate(const std::string& path, const std::string& json_text,
                   const std::string& base_dir, bool profile) {
  std::string summary;
  std::vector<std::vector<double>> rows;
  int n_dc = 0;
  {
    py::gil_scoped_release release;
    const engine::Case c = case_from(path, json_text, base_dir);
    const engine::SimulationResult r = engine::simulate(c, {});
    summary = studies::summary_json(c, r).dump();
    n_dc = c.pump->geometry.n_dc();
    if (profile)
      for (std::size_t j = 0; j < r.last_revolution.size(); ++j)
        rows.push_back(studies::sample_row(r.last_revolution[j], r.profile_phi_deg[j], false));
  }
  if (!profile) return py::make_tuple(summary, py::none());
  const auto cols = studies::sample_columns(n_dc, false);
  return py::make_tuple(summary, Table{cols, to_array(rows, cols.size())});
}

// ---- results database ----------------------------------------------------------------------

py::array_t<double> profile_array(const results::Profile& p) {
  // Column 0 is phi_deg, as in the BLOB (results/profile_blob.hpp).
  const std::size_t n = p.phi_deg.size(), m = p.columns.size();
  py::array_t<double> a = matrix(n, 1 + m);
  auto v = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < n; ++i) {
    v(i, 0) = p.phi_deg[i];
    for (std::size_t k = 0; k < m; ++k) v(i, 1 + k) = p.values[i * m + k];
  }
  return a;
}

// A read-only results::Store; close() releases the file before the object is collected.
class Database {
 public:
  explicit Database(const std::string& path) {
    results::StoreOptions o;
    o.read_only = true;
    store_.emplace(path, o);
  }
  void close() { store_.reset(); }
  bool closed() const { return !store_; }
  std::string path() const { return store().path(); }

  std::vector<std::string> studies() const { return store().study_names(); }

  std::string study_json(const std::string& name) const {
    const results::StudyInfo s = store().study(name);
    nlohmann::json j = {{"name", s.name},
                        {"source_path", s.source_path},
                        {"model_version", s.model_version},
                        {"view_name", s.view_name},
                        {"factor_columns", s.factor_columns},
                        {"record_profiles", s.record_profiles},
                        {"n_cases", s.n_cases},
                        {"created_at", s.created_at},
                        {"finished_at", s.finished_at ? nlohmann::json(*s.finished_at) : nullptr},
                        {"vdvp_version", s.vdvp_version},
                        {"git_sha", s.git_sha},
                        {"git_dirty", s.git_dirty},
                        {"build_type", s.build_type},
                        {"host", s.host},
                        {"status_counts", s.status_counts}};
    j["definition"] = s.definition;
    return j.dump();
  }

  // The bytes `vdvp export` writes (results::export_csv).
  std::string export_csv(const std::string& study, const std::string& status, bool timing) const {
    std::ostringstream out;
    results::ExportOptions o;
    o.status = status;
    o.timing = timing;
    results::export_csv(store(), study, out, o);
    return out.str();
  }

  // What `vdvp cases --format json` prints (results::export_json).
  std::string cases_json(const std::string& study, const std::string& status) const {
    results::ExportOptions o;
    o.status = status;
    return results::export_json(store(), study, o).dump();
  }

  // Per case (design order): index, case_id and the canonical JSON of the resolved case, which
  // vdvp.simulate takes as it is.
  std::vector<std::tuple<int64_t, int64_t, std::string>> case_params(
      const std::string& study, const std::string& status) const {
    std::vector<std::tuple<int64_t, int64_t, std::string>> out;
    for (const results::CaseRow& r : store().list_cases(study, status))
      out.emplace_back(r.index, r.case_id, r.params);
    return out;
  }

  // Per case (design order): index, case_id and its decoded profiles as (name, columns, array).
  py::list profiles(const std::string& study, const std::string& status) const {
    py::list out;
    for (const results::CaseRow& r : store().list_cases(study, status)) {
      py::list ps;
      for (const results::Profile& p : store().profiles(r.case_id)) {
        std::vector<std::string> cols{"phi_deg"};
        cols.insert(cols.end(), p.columns.begin(), p.columns.end());
        ps.append(py::make_tuple(p.name, cols, profile_array(p)));
      }
      out.append(py::make_tuple(r.index, r.case_id, ps));
    }
    return out;
  }

  // The fits table (Store::insert_fit) with the ids of the cases each fit used.
  std::string fits_json() const {
    nlohmann::json arr = nlohmann::json::array();
    auto st = store().db().prepare(
        "SELECT fit_id, kind, train_study, validate_study, result, created_at, vdvp_version, "
        "git_sha, git_dirty, build_type, host FROM fits ORDER BY fit_id");
    auto ids =
        store().db().prepare("SELECT case_id FROM fit_cases WHERE fit_id = ? ORDER BY case_id");
    auto opt_text = [&st](int col) {
      return st.is_null(col) ? nlohmann::json(nullptr) : nlohmann::json(st.col_text(col));
    };
    while (st.step()) {
      nlohmann::json f = {{"fit_id", st.col_int(0)},      {"kind", st.col_text(1)},
                          {"train_study", opt_text(2)},   {"validate_study", opt_text(3)},
                          {"created_at", st.col_text(5)}, {"vdvp_version", st.col_text(6)},
                          {"git_sha", st.col_text(7)},    {"git_dirty", st.col_int(8) != 0},
                          {"build_type", st.col_text(9)}, {"host", st.col_text(10)}};
      f["result"] = parse_json_text(st.col_text(4), store().path() + ": fits.result");
      std::vector<int64_t> case_ids;
      ids.bind(1, st.col_int(0));
      while (ids.step()) case_ids.push_back(ids.col_int(0));
      ids.reset();
      f["case_ids"] = case_ids;
      arr.push_back(std::move(f));
    }
    return arr.dump();
  }

 private:
  const results::Store& store() const {
    if (!store_) throw InputError("", "the database is closed");
    return *store_;
  }
  std::optional<results::Store> store_;
};

// ---- surrogates ----------------------------------------------------------------------------

// One coefficient file (engine::load_surrogates), evaluated as the simplified plant does.
class Surrogate {
 public:
  explicit Surrogate(const std::string& path) : file_(engine::load_surrogates(path)) {}
  // A coefficient file held as text (a fit stored in the database); `where` names it.
  Surrogate(const std::string& json_text, const std::string& where)
      : file_(engine::surrogates_from_json(parse_json_text(json_text, where), where)) {}

  std::string source() const { return file_.source(); }
  std::vector<std::string> names() const { return file_.names(); }
  std::string file_json() const { return file_.file().dump(); }
  // Name, response column, variable names, training box of one model.
  py::dict model_info(const std::string& name) const {
    const engine::PolynomialModel& m = file_.model(name);
    std::vector<std::string> vars;
    for (const auto& v : m.spec().variables) vars.push_back(v.name);
    py::dict d;
    d["response"] = m.spec().response;
    d["response_unit"] = m.spec().response_unit;
    d["variables"] = vars;
    d["box_min"] = m.box_min;
    d["box_max"] = m.box_max;
    return d;
  }

  // x: rows x variables, in the model's variable order and units. fits::predict evaluates
  // (after the finite and unit-range checks of a fit's inputs) and words the extrapolation
  // warnings; the per-row flag uses its rule (outside the training box by 1e-9 of the span).
  py::tuple predict(const std::string& name, py::array_t<double, py::array::c_style> x) const {
    const engine::PolynomialModel& m = file_.model(name);
    const int nv = m.num_variables();
    if (x.ndim() != 2 || x.shape(1) != nv)
      throw InputError(file_.source() + ": models." + name,
                       "expected " + std::to_string(nv) + " values per point");
    const auto n = static_cast<std::size_t>(x.shape(0));
    auto xv = x.unchecked<2>();
    fits::Dataset d;
    d.source = "predict";
    for (const auto& v : m.spec().variables) d.names.push_back(v.name);
    d.columns.assign(nv, std::vector<double>(n));
    for (std::size_t i = 0; i < n; ++i) {
      d.row_where.push_back("point " + std::to_string(i));
      for (int k = 0; k < nv; ++k) d.columns[k][i] = xv(i, k);
    }
    std::vector<std::string> warnings;
    const std::vector<double> y = fits::predict(m, d, &warnings);
    std::vector<bool> inside(n, true);
    if (m.box_min.size() == static_cast<std::size_t>(nv) &&
        m.box_max.size() == static_cast<std::size_t>(nv))
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < nv; ++k) {
          const double tol = 1e-9 * std::max(m.box_max[k] - m.box_min[k], 1e-300);
          if (d.columns[k][i] < m.box_min[k] - tol || d.columns[k][i] > m.box_max[k] + tol)
            inside[i] = false;
        }
    return py::make_tuple(py::array_t<double>(static_cast<py::ssize_t>(y.size()), y.data()), inside,
                          warnings);
  }

 private:
  engine::SurrogateFile file_;
};

// ---- duty cycles ---------------------------------------------------------------------------

// `vdvp duty SYSTEM --cycle CSV [--plant] [--from] [--to]`: the metrics JSON of --json and the
// trace of --timeseries.
py::tuple duty(const std::string& system, const std::string& cycle, const std::string& plant,
               double t_from, double t_to) {
  std::string metrics;
  control::DutyTrace trace;
  {
    py::gil_scoped_release release;
    const control::DutySystem sys = control::load_duty_system(system);
    control::CycleReadOptions ro;
    if (sys.surrogates)
      ro.range = control::range_from_surrogates(*sys.surrogates, sys.surrogate_source);
    const control::DutyCycle c = control::read_duty_cycle(cycle, ro);
    control::DutyRunOptions o;
    if (plant == "full")
      o.plant = control::PlantKind::kFull;
    else if (plant == "simplified")
      o.plant = control::PlantKind::kSimplified;
    else
      throw InputError("plant", "expected simplified or full, got \"" + plant + "\"");
    o.t_from = t_from;
    o.t_to = t_to;
    control::DutyRunResult r = control::run_duty(sys, c, o);
    metrics = control::duty_result_json(sys, o, r).dump();
    trace = std::move(r.trace);
  }
  const std::size_t n = trace.columns.empty() ? 0 : trace.columns.front().size();
  py::array_t<double> a = matrix(n, trace.columns.size());
  auto v = a.mutable_unchecked<2>();
  for (std::size_t k = 0; k < trace.columns.size(); ++k)
    for (std::size_t i = 0; i < n; ++i) v(i, k) = trace.columns[k][i];
  return py::make_tuple(metrics, Table{trace.names, a});
}

// ---- errors --------------------------------------------------------------------------------

// Raises vdvp.errors.<cls>(message, where): the Python classes carry file, key and exit code.
void raise(const char* cls, const std::string& message, const std::string& where) {
  py::object type = py::module_::import("vdvp.errors").attr(cls);
  py::object e = type(message, where);
  PyErr_SetObject(type.ptr(), e.ptr());
}

}  // namespace
}  // namespace vdvp::python

PYBIND11_MODULE(_core, m) {
  using namespace vdvp::python;
  m.doc() = "vdvp's C++ engine for the vdvp Python module (use the vdvp package, not this)";

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const vdvp::InputError& e) {
      // The message without the "where: " prefix, as `vdvp --json` reports it.
      std::string msg = e.what();
      if (!e.where().empty() && msg.rfind(e.where() + ": ", 0) == 0)
        msg = msg.substr(e.where().size() + 2);
      raise("InputError", msg, e.where());
    } catch (const vdvp::SolverError& e) {
      raise("SolverError", e.what(), "");
    }
  });

  const vdvp::results::Provenance& pv = vdvp::results::provenance();
  m.attr("version") = pv.vdvp_version;
  m.attr("git_sha") = pv.git_sha;
  m.attr("git_dirty") = pv.git_dirty;
  m.attr("model_version") = vdvp::engine::kModelVersion;

  m.def("simulate", &simulate, py::arg("path"), py::arg("json_text"), py::arg("base_dir"),
        py::arg("profile"));
  m.def("duty", &duty, py::arg("system"), py::arg("cycle"), py::arg("plant"),
        py::arg("t_from") = std::numeric_limits<double>::quiet_NaN(),
        py::arg("t_to") = std::numeric_limits<double>::quiet_NaN());

  py::class_<Database>(m, "Database")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def("close", &Database::close)
      .def_property_readonly("closed", &Database::closed)
      .def_property_readonly("path", &Database::path)
      .def("studies", &Database::studies)
      .def("study_json", &Database::study_json)
      .def("export_csv", &Database::export_csv)
      .def("cases_json", &Database::cases_json)
      .def("case_params", &Database::case_params)
      .def("profiles", &Database::profiles)
      .def("fits_json", &Database::fits_json);

  py::class_<Surrogate>(m, "Surrogate")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def(py::init<const std::string&, const std::string&>(), py::arg("json_text"),
           py::arg("where"))
      .def_property_readonly("source", &Surrogate::source)
      .def("names", &Surrogate::names)
      .def("file_json", &Surrogate::file_json)
      .def("model_info", &Surrogate::model_info)
      .def("predict", &Surrogate::predict);
}
