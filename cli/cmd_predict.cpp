// vdvp predict COEFFS.json --at var=value ... | --csv IN --out OUT: evaluates the polynomials of
// a coefficient file (`vdvp fit surrogate --out`, any spec) at points given by variable name.
// Each response is printed (or written) under its column name; a point outside a model's
// training box is evaluated, flagged (outside_box) and warned about on stderr.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>

#include "cli/commands.hpp"
#include "common/csv.hpp"
#include "common/error.hpp"
#include "engine/io/surrogate_io.hpp"
#include "fits/output_file.hpp"

namespace vdvp::cli {
namespace {

struct PredictArgs {
  std::string coeffs, csv, out;
  std::vector<std::string> at;
  bool json = false;
};

std::string g(double v, int prec = 10) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

// The file's models with the key each result goes under: the response column (q_a_mean_lpm),
// or the model name where two models of the file share a response.
struct Output {
  const engine::PolynomialModel* model;
  std::string key;
};

std::vector<Output> outputs(const engine::SurrogateFile& f) {
  std::vector<Output> out;
  std::map<std::string, int> count;
  for (const auto& n : f.names()) ++count[f.model(n).spec().response];
  for (const auto& n : f.names()) {
    const auto& m = f.model(n);
    out.push_back({&m, count[m.spec().response] > 1 ? n : m.spec().response});
  }
  return out;
}

// The variables the models take, first-seen order.
std::vector<std::string> variables(const std::vector<Output>& outs) {
  std::vector<std::string> v;
  for (const auto& o : outs)
    for (const auto& pv : o.model->spec().variables)
      if (std::find(v.begin(), v.end(), pv.name) == v.end()) v.push_back(pv.name);
  return v;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// "name=value" pairs of --at; each name a variable of the file, each value a finite number.
std::map<std::string, double> parse_at(const std::vector<std::string>& at,
                                       const std::vector<std::string>& vars,
                                       const std::string& source) {
  std::map<std::string, double> out;
  for (const auto& a : at) {
    const auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError("--at " + a, "expected NAME=VALUE, e.g. speed_rpm=1500");
    const std::string name = a.substr(0, eq);
    if (std::find(vars.begin(), vars.end(), name) == vars.end())
      throw InputError("--at " + a, "'" + name + "' is not a variable of " + source +
                                        " (its models take " + join(vars) + ")");
    const auto v = parse_number(a.substr(eq + 1));
    if (!v || !std::isfinite(*v))
      throw InputError("--at " + a, "'" + a.substr(eq + 1) + "' is not a finite number");
    if (!out.emplace(name, *v).second) throw InputError("--at " + a, "'" + name + "' given twice");
  }
  return out;
}

// Where x (the model's variables, in order) leaves the model's training box, for a warning;
// "" when inside (or when the file stores no box). Tolerance as PlantSurrogates::inside_box.
std::string outside(const engine::PolynomialModel& m, const double* x) {
  const int nv = m.num_variables();
  if (static_cast<int>(m.box_min.size()) != nv || static_cast<int>(m.box_max.size()) != nv)
    return "";
  std::string s;
  for (int v = 0; v < nv; ++v) {
    const double tol = 1e-9 * std::max(m.box_max[v] - m.box_min[v], 1e-300);
    if (x[v] < m.box_min[v] - tol || x[v] > m.box_max[v] + tol)
      s += (s.empty() ? "" : ", ") + m.spec().variables[v].name + " = " + g(x[v], 6) +
           " outside [" + g(m.box_min[v], 6) + ", " + g(m.box_max[v], 6) + "]";
  }
  return s;
}

// Evaluates every output at one point (values by variable name); `where` lists the models whose
// box the point leaves and why.
std::vector<double> evaluate(const std::vector<Output>& outs,
                             const std::map<std::string, double>& x,
                             std::vector<std::string>* where) {
  std::vector<double> y;
  for (const auto& o : outs) {
    double xv[engine::PolynomialSpec::kMaxVariables];
    const auto& sv = o.model->spec().variables;
    for (size_t v = 0; v < sv.size(); ++v) xv[v] = x.at(sv[v].name);
    y.push_back(o.model->evaluate(xv));
    if (const auto w = outside(*o.model, xv); !w.empty())
      where->push_back(o.model->spec().name + ": " + w);
  }
  return y;
}

int run_point(const PredictArgs& a, const std::vector<Output>& outs,
              const std::vector<std::string>& vars) {
  const auto x = parse_at(a.at, vars, a.coeffs);
  std::vector<std::string> missing;
  for (const auto& v : vars)
    if (!x.count(v)) missing.push_back(v);
  if (!missing.empty())
    throw InputError("--at", "missing " + join(missing) + " (the models of " + a.coeffs + " take " +
                                 join(vars) + "; give each as --at NAME=VALUE)");
  std::vector<std::string> where;
  const auto y = evaluate(outs, x, &where);
  for (const auto& w : where)
    std::cerr << "vdvp predict: warning: outside the training box, extrapolating: " << w << "\n";
  if (a.json) {
    nlohmann::json j = nlohmann::json::object();
    for (size_t k = 0; k < outs.size(); ++k) j[outs[k].key] = y[k];
    j["outside_box"] = !where.empty();
    std::cout << j.dump(2) << "\n";
  } else {
    for (size_t k = 0; k < outs.size(); ++k)
      std::cout << outs[k].key << " = " << g(y[k]) << " " << outs[k].model->spec().response_unit
                << "\n";
    std::cout << (where.empty() ? "inside the training box\n"
                                : "outside the training box (extrapolated)\n");
  }
  return 0;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// Every row of IN with the responses and outside_box appended; variables not in IN may be fixed
// by --at for all rows (a column and an --at of the same name is ambiguous: refused).
int run_csv(const PredictArgs& a, const std::vector<Output>& outs,
            const std::vector<std::string>& vars) {
  if (a.out.empty()) throw InputError("vdvp predict", "--csv IN needs --out OUT");
  const CsvTable t = read_csv_file(a.csv, "point CSV");
  const auto fixed = parse_at(a.at, vars, a.coeffs);
  std::vector<int> col(vars.size(), -1);
  std::vector<std::string> missing;
  for (size_t v = 0; v < vars.size(); ++v) {
    col[v] = t.find(vars[v]);
    if (col[v] >= 0 && fixed.count(vars[v]))
      throw InputError("--at " + vars[v], "also a column of " + a.csv + "; give it once");
    if (col[v] < 0 && !fixed.count(vars[v])) missing.push_back(vars[v]);
  }
  if (!missing.empty())
    throw InputError(a.csv, "no column " + join(missing) + " (the models of " + a.coeffs +
                                " take " + join(vars) + "; a variable may be fixed by --at)");
  for (const auto& o : outs)
    if (t.find(o.key) >= 0 || o.key == "outside_box")
      throw InputError(
          a.csv, "has a column '" + o.key + "', the name of a prediction: rename it or drop it");
  if (t.find("outside_box") >= 0)
    throw InputError(a.csv, "has a column 'outside_box', the name of the box flag");

  std::ostringstream os;
  os << std::setprecision(17);
  for (size_t c = 0; c < t.header.size(); ++c) os << (c ? "," : "") << csv_field(t.header[c]);
  for (const auto& o : outs) os << (t.header.empty() ? "" : ",") << csv_field(o.key);
  os << ",outside_box\n";
  int n_outside = 0;
  std::string first;
  for (const auto& row : t.rows) {
    std::map<std::string, double> x = fixed;
    for (size_t v = 0; v < vars.size(); ++v)
      if (col[v] >= 0) x[vars[v]] = csv_number(t, row, static_cast<size_t>(col[v]));
    std::vector<std::string> where;
    const auto y = evaluate(outs, x, &where);
    for (size_t c = 0; c < row.fields.size(); ++c) os << (c ? "," : "") << csv_field(row.fields[c]);
    for (double v : y) os << "," << v;
    os << "," << (where.empty() ? "false" : "true") << "\n";
    if (!where.empty() && n_outside++ == 0) first = t.where(row) + ": " + where.front();
  }
  fits::write_file_atomic(a.out, os.str());
  if (n_outside > 0)
    std::cerr << "vdvp predict: warning: " << n_outside << " of " << t.rows.size()
              << " points outside the training box, extrapolated (first: " << first << ")\n";
  if (a.json) {
    std::cout << nlohmann::json{{"points", t.rows.size()},
                                {"outside_box", n_outside},
                                {"out", a.out}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << "wrote " << t.rows.size() << " predictions to " << a.out << " (" << n_outside
              << " outside the training box)\n";
  }
  return 0;
}

int run_predict(const PredictArgs& a) {
  const engine::SurrogateFile f = engine::load_surrogates(a.coeffs);
  const auto outs = outputs(f);
  const auto vars = variables(outs);
  if (!a.csv.empty()) return run_csv(a, outs, vars);
  if (!a.out.empty()) throw InputError("vdvp predict", "--out needs --csv IN");
  return run_point(a, outs, vars);
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<PredictArgs>();
  sub.add_option("COEFFS", a->coeffs, "coefficient file (vdvp fit surrogate --out)")->required();
  sub.add_option("--at", a->at,
                 "a variable's value, NAME=VALUE in the unit of its name (speed_rpm=1500); "
                 "repeat for each variable; with --csv, fixes a variable for every row");
  sub.add_option("--csv", a->csv, "CSV of points, a column per variable (other columns kept)");
  sub.add_option("--out", a->out,
                 "with --csv: CSV to write, the input's columns, one per response and "
                 "outside_box");
  sub.add_flag("--json", a->json,
               "print {RESPONSE: value, ..., \"outside_box\": bool} (with --csv: {points, "
               "outside_box, out})");
  return [a] { return run_predict(*a); };
}

const Registrar reg{
    {"predict", setup, "evaluate a coefficient file's surrogates at points (--at or --csv)"}};

}  // namespace
}  // namespace vdvp::cli
