// The Python module `smctune` (pybind11; the one file that uses it): the library's three jobs
// from Python. Configs are loaded by the same loaders as `smctune tune` and `smctune simulate`,
// a run's signals are numpy views of its trajectory, a tuning runs without the GIL (a Python
// thread runs beside it) and stops cleanly on Ctrl-C with the best gains so far, and bad input
// raises ValueError with the command line's "KEY = VALUE violates: RULE" message.
// Resume, report and check-plant run the command line's own code in-process (RunCli).

#include <dlfcn.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "smctune/cli/cli.h"
#include "smctune/config/data_files.h"
#include "smctune/config/gain_set_run.h"
#include "smctune/config/run_config.h"
#include "smctune/config/tune_config.h"
#include "smctune/controllers/controller_table.h"
#include "smctune/core/atomic_file.h"
#include "smctune/core/config_error.h"
#include "smctune/problems/plant_file.h"
#include "smctune/problems/plant_table.h"
#include "smctune/report/json_io.h"
#include "smctune/report/trajectory_csv.h"

namespace py = pybind11;

namespace smctune {
namespace {

// A Python value as config text: bool "true"/"false", a float as its shortest round trip, a
// list as its items separated by spaces.
std::string ConfigText(const std::string& key, const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::float_>(v)) return py::repr(v).cast<std::string>();
  if (py::isinstance<py::int_>(v) || py::isinstance<py::str>(v)) return py::str(v).cast<std::string>();
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string joined;
    for (const auto& item : v) joined += (joined.empty() ? "" : " ") + ConfigText(key, item);
    return joined;
  }
  throw ConfigError(key + " = " + py::repr(v).cast<std::string>() +
                    " violates: a value is a str, bool, int, float or a list of them");
}

// {"global.max_evaluations": 50} -> {"global.max_evaluations=50"}
std::vector<std::string> Overrides(const py::dict& d) {
  std::vector<std::string> out;
  for (const auto& [k, v] : d) {
    const std::string key = py::str(k).cast<std::string>();
    out.push_back(key + "=" + ConfigText(key, v));
  }
  return out;
}

py::dict EntriesDict(const std::vector<ConfigEntry>& entries) {
  py::dict d;
  for (const auto& e : entries) d[py::str(e.key)] = e.value;
  return d;
}

// The command line in-process, without the GIL: its exit code and output.
struct CliOutcome {
  int code = 0;
  std::string out, err;
};
CliOutcome Cli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  CliOutcome c;
  {
    py::gil_scoped_release release;
    c.code = RunCli(args, out, err);
  }
  c.out = out.str();
  c.err = err.str();
  return c;
}
std::string Trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}
// Exit 2 (bad input) raises ValueError, 1 (a run that failed, an I/O error) RuntimeError.
void RaiseOnFailure(const CliOutcome& c) {
  if (c.code == kExitUsage) throw ConfigError(Trimmed(c.err));
  if (c.code == kExitFailure) throw std::runtime_error(Trimmed(c.err));
}

// ---- Configs ------------------------------------------------------------------------------

struct PyTuneConfig {
  std::string path;
  std::vector<std::string> overrides;
  std::shared_ptr<const TuneConfig> config;
};

PyTuneConfig LoadConfig(const std::string& path, const py::dict& overrides, py::object budget) {
  PyTuneConfig c{path, Overrides(overrides), nullptr};
  auto loaded = std::make_shared<TuneConfig>(LoadTuneConfig(path, c.overrides));
  if (!budget.is_none()) {
    for (auto& o : BudgetOverrides(*loaded, budget.cast<long>(), c.overrides)) {
      c.overrides.push_back(std::move(o));
    }
    loaded = std::make_shared<TuneConfig>(LoadTuneConfig(path, c.overrides));
  }
  c.config = std::move(loaded);
  return c;
}

struct PyRun {
  std::string path;
  std::vector<std::string> overrides;
  std::shared_ptr<const RunConfig> run;
};

PyRun LoadRun(const std::string& path, const std::vector<std::string>& overrides) {
  return {path, overrides, std::make_shared<const RunConfig>(LoadRunConfig(path, overrides))};
}

// ---- Tuning results -----------------------------------------------------------------------

struct PyTuneResult {
  std::shared_ptr<const TuningResult> result;
  std::vector<ConfigEntry> effective;  // as loaded (StoredInFolder when saved)
};

py::dict GainsDict(const GainSetResult& g) {
  py::dict d;
  for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
    d[py::str(g.gain_names[i])] = g.gains[static_cast<Eigen::Index>(i)];
  }
  return d;
}

// One gain set of a result, as a read-only view that keeps the result alive.
struct PyGainSet {
  std::shared_ptr<const TuningResult> owner;
  const GainSetResult* set = nullptr;
};

PyTuneResult LoadGains(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("load_gains: cannot read " + path);
  std::stringstream text;
  text << in.rdbuf();
  auto result = std::make_shared<const TuningResult>(ParseTuningResult(text.str(), path));
  return {result, result->effective_config};
}

// ---- Tuning -------------------------------------------------------------------------------

// A TuningObserver that hands each event to a Python callable (under the GIL) as a dict; a
// callable that raises stops the tuning, and its exception is raised again by tune().
class PyObserver final : public TuningObserver {
 public:
  PyObserver(py::object fn, std::atomic<bool>* stop) : fn_(std::move(fn)), stop_(stop) {}

  void OnStageStart(const std::string& controller, TuningStage stage, const std::string& method,
                    long budget) override {
    static const char* const kStages[] = {"global", "local", "pareto", "adversarial"};
    Call([&] {
      return py::dict(py::arg("event") = "stage", py::arg("controller") = controller,
                      py::arg("stage") = kStages[static_cast<int>(stage)],
                      py::arg("method") = method, py::arg("budget") = budget);
    });
  }
  void OnEvaluation(long evaluations, double best_cost) override {
    Call([&] {
      return py::dict(py::arg("event") = "evaluation", py::arg("evaluations") = evaluations,
                      py::arg("best_cost") = best_cost);
    });
  }
  void OnBestGains(const Gains& gains, double best_cost) override {
    Call([&] {
      return py::dict(py::arg("event") = "best", py::arg("best_cost") = best_cost,
                      py::arg("gains") = std::vector<double>(gains.data(), gains.data() + gains.size()));
    });
  }
  // The callable's exception, to raise again with the GIL held.
  std::unique_ptr<py::error_already_set> error;

 private:
  template <typename Event>
  void Call(const Event& event) {
    if (fn_.is_none() || error) return;
    py::gil_scoped_acquire gil;
    try {
      fn_(event());
    } catch (py::error_already_set& e) {
      error = std::make_unique<py::error_already_set>(std::move(e));
      *stop_ = true;
    }
  }
  py::object fn_;
  std::atomic<bool>* stop_;
};

PyTuneResult RunTune(const PyTuneConfig& c, py::object observer, py::object threads) {
  TuningOptions options = c.config->options;
  if (!threads.is_none()) {
    const long n = threads.cast<long>();
    if (!(n >= 1 && n <= 1024)) {
      throw ConfigError("threads = " + std::to_string(n) + " violates: 1 <= threads <= 1024");
    }
    options.threads = static_cast<int>(n);
  }
  std::atomic<bool> stop{false};
  PyObserver watch(std::move(observer), &stop);
  auto result = std::make_shared<TuningResult>();
  std::exception_ptr failure;
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::thread worker;
  {
    py::gil_scoped_release release;
    worker = std::thread([&] {
      try {
        *result = Tune(c.config->problem, options, &watch, &stop);
      } catch (...) {
        failure = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m);
      done = true;
      cv.notify_all();
    });
  }
  // Wait without the GIL; between waits let Python run its signal handlers: Ctrl-C
  // (KeyboardInterrupt) stops the tuning as the command line's SIGINT does.
  std::unique_ptr<py::error_already_set> interrupt;
  for (bool finished = false; !finished;) {
    {
      py::gil_scoped_release release;
      std::unique_lock<std::mutex> lock(m);
      finished = cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; });
    }
    if (!finished && !interrupt && PyErr_CheckSignals() != 0) {
      interrupt = std::make_unique<py::error_already_set>();
      stop = true;
    }
  }
  {
    py::gil_scoped_release release;
    worker.join();
  }
  if (watch.error) {
    watch.error->restore();
    throw py::error_already_set();
  }
  if (interrupt && !interrupt->matches(PyExc_KeyboardInterrupt)) {
    interrupt->restore();
    throw py::error_already_set();
  }
  if (failure) std::rethrow_exception(failure);
  result->config_source = c.config->source;
  result->effective_config = c.config->effective;
  return {result, c.config->effective};
}

// ---- Simulation ---------------------------------------------------------------------------

struct PySimulation {
  std::shared_ptr<const RunConfig> run;
  SimulationResult result;
  TrackingMetrics metrics;
};

// A read-only numpy view of an Eigen column-major matrix (rows = samples) that keeps `owner`.
py::array View(const Eigen::MatrixXd& m, py::handle owner) {
  const auto s = static_cast<py::ssize_t>(sizeof(double));
  py::array a(py::dtype::of<double>(), {static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())},
              {s, s * static_cast<py::ssize_t>(m.rows())}, m.data(), owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}
py::array View(const Eigen::VectorXd& v, py::handle owner) {
  py::array a(py::dtype::of<double>(), {static_cast<py::ssize_t>(v.size())},
              {static_cast<py::ssize_t>(sizeof(double))}, v.data(), owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

// A Simulation property: the view of one of its trajectory's arrays (kept alive by the view).
template <typename Array>
auto TrajectoryView(Array Trajectory::*member) {
  return [member](py::object self) {
    return View(self.cast<const PySimulation&>().result.trajectory.*member, self);
  };
}

py::dict MetricsDict(const PySimulation& s) {
  const Plant& plant = *s.run->plants.truth;
  py::dict rmse, effort;
  for (std::size_t c = 0; c < s.metrics.error_rmse.size(); ++c) {
    const SignalInfo e = ErrorSignalOfColumn(plant, static_cast<int>(c));
    rmse[py::str(e.name)] = py::dict(py::arg("value") = s.metrics.error_rmse[c], py::arg("unit") = e.unit);
  }
  for (std::size_t j = 0; j < s.metrics.effort.size(); ++j) {
    const auto& in = plant.shape().inputs[j];
    const InputEffort& e = s.metrics.effort[j];
    effort[py::str(in.name)] = py::dict(
        py::arg("unit") = in.unit, py::arg("max_abs") = e.max_abs, py::arg("rms") = e.rms,
        py::arg("total_variation_per_s") = e.total_variation_per_s,
        py::arg("saturated_fraction") = e.saturated_fraction,
        py::arg("command_min") = e.command_min, py::arg("command_max") = e.command_max,
        py::arg("command_excess") = e.command_excess);
  }
  return py::dict(py::arg("window_s") = std::vector<double>{s.metrics.window.start_s, s.metrics.window.end_s},
                  py::arg("rmse") = rmse, py::arg("effort") = effort);
}

// The gains of a simulation: a dict {gain: value} or a GainSet (its controller too), as
// controller keys; or "FILE[:SET]" of a gains.json.
std::vector<std::string> GainKeys(const py::object& gains) {
  if (gains.is_none()) return {};
  if (py::isinstance<PyGainSet>(gains)) return GainSetKeys(*gains.cast<const PyGainSet&>().set);
  if (py::isinstance<py::str>(gains)) {
    const auto [file, set] = SplitGainSetSpec(gains.cast<std::string>());
    const PyTuneResult r = LoadGains(file);
    return GainSetKeys(FindGainSet(*r.result, set, file));
  }
  if (py::isinstance<py::dict>(gains)) {
    std::vector<std::string> keys;
    for (auto& o : Overrides(gains.cast<py::dict>())) keys.push_back("controller." + o);
    return keys;
  }
  throw ConfigError("gains = " + py::repr(gains).cast<std::string>() +
                    " violates: gains are a dict {gain: value}, a GainSet or \"FILE[:SET]\"");
}

// simulate(..., raise_on_failure=True): a run that did not finish, as an exception.
class SimulationFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

PySimulation RunSimulation(const py::object& what, const py::object& gains, const py::dict& overrides,
                      const py::object& scenario, bool raise_on_failure) {
  std::vector<std::string> keys;
  std::string path;
  if (py::isinstance<PyRun>(what)) {
    const PyRun& r = what.cast<const PyRun&>();
    path = r.path;
    keys = r.overrides;
  } else if (py::isinstance<py::str>(what)) {
    path = what.cast<std::string>();
  } else if (what.is_none()) {
    // The report's nominal case of a tuning's gain set: the whole run from the tuning's config.
    const std::string name = scenario.is_none() ? "" : scenario.cast<std::string>();
    if (py::isinstance<PyGainSet>(gains)) {
      keys = NominalRunKeys(*gains.cast<const PyGainSet&>().owner, name, "the tuning result");
    } else if (py::isinstance<py::str>(gains)) {
      const auto [file, set] = SplitGainSetSpec(gains.cast<std::string>());
      keys = NominalRunKeys(*LoadGains(file).result, name, file);
    } else {
      throw ConfigError("simulate: without a config, gains (a GainSet or \"FILE[:SET]\") name "
                        "the run");
    }
  } else {
    throw ConfigError("simulate: config = " + py::repr(what).cast<std::string>() +
                      " violates: a path, a Run (load_run) or None with gains = \"FILE[:SET]\"");
  }
  for (auto& k : GainKeys(gains)) keys.push_back(std::move(k));
  for (auto& k : Overrides(overrides)) keys.push_back(std::move(k));
  PySimulation s;
  s.run = LoadRun(path, keys).run;
  {
    py::gil_scoped_release release;
    s.result = SimulateRun(*s.run);
    s.metrics = ComputeMetrics(s.result.trajectory, *s.run->plants.truth, s.run->window);
  }
  if (raise_on_failure && !s.result.ok()) throw SimulationFailed(s.result.message);
  return s;
}

// Names and units of a trajectory's columns, by array.
py::dict Columns(const PySimulation& s) {
  const Plant& plant = *s.run->plants.truth;
  const Controller& controller = *s.run->controller;
  const auto& shape = plant.shape();
  py::list states, outputs, inputs, errors;
  const auto pair = [](const std::string& name, const std::string& unit) {
    return py::make_tuple(name, unit);
  };
  for (const auto& x : shape.states) states.append(pair(x.name, x.unit));
  for (const auto& y : shape.outputs) {
    for (int m = 0; m < controller.num_internal_states(); ++m) {
      states.append(pair("z" + std::to_string(m + 1) + "_" + y.name,
                         PerSecondUnit(y.unit, controller.internal_state_time_exponent(m))));
    }
  }
  for (const auto& y : shape.outputs) outputs.append(pair(y.name, y.unit));
  for (const auto& y : shape.outputs) {
    for (int k = 0; k < plant.chain_order(); ++k) {
      const SignalInfo e = ErrorSignal(y, k);
      errors.append(pair(e.name, e.unit));
    }
  }
  for (const auto& u : shape.inputs) inputs.append(pair(u.name, u.unit));
  py::list sliding;
  for (const auto& y : shape.outputs) {
    sliding.append(pair("sliding_" + y.name, PerSecondUnit(y.unit, controller.sliding_time_exponent())));
  }
  return py::dict(py::arg("t") = py::make_tuple("t", "s"), py::arg("states") = states,
                  py::arg("reference") = outputs, py::arg("errors") = errors,
                  py::arg("u") = inputs, py::arg("u_cmd") = inputs, py::arg("sliding") = sliding);
}

std::vector<double> Values(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

// A tuned set's stages as dicts: the global and local stages, the polish, the searches.
py::dict Stages(const GainSetResult& g) {
  py::list searches;
  for (const auto& r : g.searches) {
    searches.append(py::dict(py::arg("seed") = r.seed, py::arg("budget") = r.budget,
                             py::arg("evaluations") = r.evaluations,
                             py::arg("global_cost") = r.global_cost, py::arg("cost") = r.cost));
  }
  return py::dict(
      py::arg("global") = py::dict(py::arg("evaluations") = g.global.evaluations,
                                   py::arg("cost") = g.global.cost, py::arg("status") = g.global.status),
      py::arg("local") = py::dict(py::arg("run") = g.local_run, py::arg("iterations") = g.local.iterations,
                                  py::arg("evaluations") = g.local.evaluations,
                                  py::arg("start_cost") = g.local.start_cost,
                                  py::arg("final_cost") = g.local.final_cost,
                                  py::arg("accepted") = g.local.accepted),
      py::arg("polish") = py::dict(py::arg("run") = g.polish.run, py::arg("algorithm") = g.polish.algorithm,
                                   py::arg("evaluations") = g.polish.evaluations,
                                   py::arg("start_cost") = g.polish.start_cost,
                                   py::arg("final_cost") = g.polish.final_cost,
                                   py::arg("accepted") = g.polish.accepted),
      py::arg("searches") = searches, py::arg("agreed") = g.agreement.reached,
      py::arg("spread") = g.agreement.spread, py::arg("evaluations") = g.evaluations,
      py::arg("wall_time_s") = g.wall_time_s);
}

// d ln J / d ln g per gain, the singular values and the condition number at the tuned set.
py::object Sensitivity(const GainSetResult& g) {
  if (!g.sensitivity_run) return py::none();
  py::dict per_gain;
  for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
    per_gain[py::str(g.gain_names[i])] = g.sensitivity.log_sensitivity[static_cast<Eigen::Index>(i)];
  }
  return py::dict(py::arg("log_sensitivity") = per_gain,
                  py::arg("singular_values") = Values(g.sensitivity.singular_values),
                  py::arg("condition_number") = g.sensitivity.condition_number);
}

// The installed module lies in <prefix>/lib/pythonX.Y/site-packages: the shipped configs and
// plant files are in <prefix>/share/smctune, where the smctune executable finds them next to
// itself (data_files.h). The interpreter is not there, so the module names the folder in
// SMCTUNE_DATA_DIR unless the caller set it.
void FindInstalledData() {
  if (const char* env = std::getenv("SMCTUNE_DATA_DIR"); env != nullptr && *env != '\0') return;
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&FindInstalledData), &info) == 0 || info.dli_fname == nullptr) {
    return;
  }
  const std::filesystem::path data = std::filesystem::path(info.dli_fname).parent_path() / ".." /
                                     ".." / ".." / "share" / "smctune";
  std::error_code ec;
  if (std::filesystem::is_directory(data / "configs", ec)) {
    setenv("SMCTUNE_DATA_DIR", data.lexically_normal().c_str(), 0);
  }
}

}  // namespace
}  // namespace smctune

PYBIND11_MODULE(smctune, m) {
  using namespace smctune;
  m.doc() =
      "smctune: simulate closed loops of nonlinear plants under sliding-mode controllers and "
      "tune their gains robustly (the library behind the smctune command; SI units "
      "throughout). See docs/python.md.";
  m.attr("__version__") = SmctuneVersion();
  FindInstalledData();
  py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);
  static py::exception<SimulationFailed> simulation_error(m, "SimulationError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const SimulationFailed& e) {
      simulation_error(e.what());
    }
  });

  py::class_<PyTuneConfig>(m, "TuneConfig",
                           "A validated tune config (load_config): what `smctune tune` builds.")
      .def_property_readonly("source", [](const PyTuneConfig& c) { return c.config->source; })
      .def_property_readonly("plant", [](const PyTuneConfig& c) { return c.config->problem.plant->name; })
      .def_property_readonly("controllers",
                             [](const PyTuneConfig& c) { return c.config->problem.controllers; })
      .def_property_readonly("overrides", [](const PyTuneConfig& c) { return c.overrides; })
      .def_property_readonly(
          "effective", [](const PyTuneConfig& c) { return EntriesDict(c.config->effective); },
          "every key with its value, defaults included (as gains.json stores it)")
      .def(
          "keys",
          [](const PyTuneConfig& c) {
            py::list out;
            for (const auto& k : DescribeTuneKeys(c.path, c.overrides)) {
              out.append(py::dict(py::arg("key") = k.key, py::arg("value") = k.value,
                                  py::arg("unit") = k.unit, py::arg("doc") = k.doc,
                                  py::arg("rule") = k.rule, py::arg("choices") = k.choices));
            }
            return out;
          },
          "every key of the config: value, unit, meaning and rules (`smctune list keys`)")
      .def("__repr__", [](const PyTuneConfig& c) {
        return "<smctune.TuneConfig " + c.config->source + " (" + c.config->problem.plant->name + ")>";
      });

  py::class_<PyRun>(m, "Run", "A validated simulate config (load_run): one closed-loop run.")
      .def_property_readonly("source", [](const PyRun& r) { return r.run->source; })
      .def_property_readonly("plant", [](const PyRun& r) { return r.run->plant->name; })
      .def_property_readonly("controller", [](const PyRun& r) { return r.run->controller_name; })
      .def_property_readonly("scenario", [](const PyRun& r) { return r.run->scenario_name; })
      .def_property_readonly("effective", [](const PyRun& r) { return EntriesDict(r.run->effective); })
      .def("__repr__", [](const PyRun& r) {
        return "<smctune.Run " + r.run->plant->name + " / " + r.run->controller_name + " / " +
               r.run->scenario_name + ">";
      });

  py::class_<PyGainSet>(m, "GainSet", "One gain set of a tuning result (published or tuned).")
      .def_property_readonly("name", [](const PyGainSet& g) { return g.set->name; })
      .def_property_readonly("controller", [](const PyGainSet& g) { return g.set->controller; })
      .def_property_readonly("tuned", [](const PyGainSet& g) { return g.set->tuned; })
      .def_property_readonly("gains", [](const PyGainSet& g) { return GainsDict(*g.set); },
                             "{gain: value} in the controller's order")
      .def_property_readonly("ok", [](const PyGainSet& g) { return g.set->evaluation.ok; },
                             "every run of the tuning set succeeded")
      .def_property_readonly("robust_objective",
                             [](const PyGainSet& g) { return g.set->evaluation.cost; })
      .def_property_readonly(
          "J", [](const PyGainSet& g) { return std::sqrt(g.set->evaluation.aggregate); },
          "the aggregate of the members' scores (1 = the published INTSMC gains)")
      .def_property_readonly("scores",
                             [](const PyGainSet& g) { return g.set->evaluation.scenario_score; },
                             "J_s per tuning-set member")
      .def_property_readonly("rmse", [](const PyGainSet& g) { return g.set->evaluation.rmse; },
                             "[member][output] RMSE of the tracking error (output units)")
      .def_property_readonly("feasible",
                             [](const PyGainSet& g) { return FeasibleMembers(g.set->evaluation); })
      .def_property_readonly("failures", [](const PyGainSet& g) { return g.set->evaluation.failures; })
      .def_property_readonly("stages", [](const PyGainSet& g) { return Stages(*g.set); },
                             "a tuned set's global and local stages, polish and searches")
      .def_property_readonly("sensitivity", [](const PyGainSet& g) { return Sensitivity(*g.set); },
                             "d ln J / d ln g per gain, singular values, condition number (None: "
                             "not computed)")
      .def("__repr__", [](const PyGainSet& g) {
        return "<smctune.GainSet " + g.set->name + " J=" + std::to_string(std::sqrt(g.set->evaluation.aggregate)) + ">";
      });

  py::class_<PyTuneResult>(m, "TuneResult", "A tuning's result (what gains.json holds).")
      .def_property_readonly("plant", [](const PyTuneResult& r) { return r.result->plant; })
      .def_property_readonly("interrupted", [](const PyTuneResult& r) { return r.result->interrupted; },
                             "stopped (Ctrl-C) before the end: the best gains so far")
      .def_property_readonly("gain_sets",
                             [](const PyTuneResult& r) {
                               std::vector<PyGainSet> sets;
                               for (const auto& g : r.result->gain_sets) sets.push_back({r.result, &g});
                               return sets;
                             })
      .def(
          "gain_set",
          [](const PyTuneResult& r, const std::string& name) {
            return PyGainSet{r.result, &FindGainSet(*r.result, name, "the result")};
          },
          py::arg("name") = "", "a gain set by name; \"\": the winner (the report's)")
      .def_property_readonly("members",
                             [](const PyTuneResult& r) {
                               std::vector<std::string> labels;
                               for (const auto& member : r.result->members) labels.push_back(member.label);
                               return labels;
                             })
      .def_property_readonly("wall_time_s", [](const PyTuneResult& r) { return r.result->wall_time_s; })
      .def_property_readonly(
          "pareto",
          [](const PyTuneResult& r) {
            py::list points;
            for (const auto& p : r.result->pareto.points) {
              points.append(py::dict(
                  py::arg("controller") = p.controller, py::arg("gain_set") = p.gain_set,
                  py::arg("factor") = p.factor, py::arg("gains") = Values(p.gains),
                  py::arg("effort") = p.effort, py::arg("worst_score") = p.worst_score,
                  py::arg("worst_rmse") = p.worst_rmse, py::arg("ok") = p.ok,
                  py::arg("within_limit") = p.within_limit, py::arg("dominated") = p.dominated));
            }
            return points;
          },
          "the accuracy-effort sweep's points (effort relative to the reference)")
      .def("to_json", [](const PyTuneResult& r) { return TuningResultJson(*r.result); },
           "gains.json's text")
      .def(
          "save",
          [](const PyTuneResult& r, const std::string& folder) {
            std::filesystem::create_directories(folder);
            TuningResult stored = *r.result;
            stored.effective_config = StoredInFolder(r.effective, folder);
            WriteFileAtomically(folder + "/gains.json", TuningResultJson(stored));
            return folder + "/gains.json";
          },
          py::arg("folder"), "writes FOLDER/gains.json (atomically); report(FOLDER) reports it")
      .def("__repr__", [](const PyTuneResult& r) {
        return "<smctune.TuneResult " + r.result->plant + ", " +
               std::to_string(r.result->gain_sets.size()) + " gain sets" +
               (r.result->interrupted ? ", interrupted" : "") + ">";
      });

  py::class_<PySimulation>(m, "Simulation",
                           "One closed-loop run: status, numpy views of its trajectory (rows = "
                           "samples of the output grid; columns named in `columns`), metrics.")
      .def_property_readonly("status", [](const PySimulation& s) { return std::string(ToString(s.result.status)); })
      .def_property_readonly("ok", [](const PySimulation& s) { return s.result.ok(); })
      .def_property_readonly("message", [](const PySimulation& s) { return s.result.message; })
      .def_property_readonly("t_reached", [](const PySimulation& s) { return s.result.t_reached; })
      .def_property_readonly("t", TrajectoryView(&Trajectory::time))
      .def_property_readonly("states", TrajectoryView(&Trajectory::states))
      .def_property_readonly("reference", TrajectoryView(&Trajectory::reference))
      .def_property_readonly("errors", TrajectoryView(&Trajectory::errors))
      .def_property_readonly("u", TrajectoryView(&Trajectory::inputs))
      .def_property_readonly("u_cmd", TrajectoryView(&Trajectory::commands))
      .def_property_readonly("sliding", TrajectoryView(&Trajectory::sliding))
      .def_property_readonly("columns", &Columns, "(name, SI unit) of every column, by array")
      .def_property_readonly("metrics", &MetricsDict,
                             "RMSE of every error state and the effort of every input, with units")
      .def_property_readonly("stats",
                             [](const PySimulation& s) {
                               const auto& st = s.result.stats;
                               return py::dict(py::arg("method") = std::string(ToString(s.result.method)),
                                               py::arg("steps") = st.steps,
                                               py::arg("rhs_evals") = st.total_rhs_evals(),
                                               py::arg("restarts") = st.restarts,
                                               py::arg("wall_time_s") = st.wall_time_s);
                             })
      .def(
          "summary_json",
          [](const PySimulation& s) {
            return SimulationSummaryJson(s.run->effective, *s.run->plants.truth, *s.run->controller,
                                         s.run->gains, s.result, s.metrics);
          },
          "summary.json's text, as `smctune simulate` writes it")
      .def("__repr__", [](const PySimulation& s) { return "<smctune.Simulation " + s.result.message + ">"; });

  m.def("load_config", &LoadConfig, py::arg("path"), py::arg("overrides") = py::dict(),
        py::arg("budget") = py::none(),
        "Loads and validates a tune config (a path, or a shipped config's name such as "
        "'robot_2dof') with {key: value} overrides; `budget` scales every simulation budget "
        "as `smctune tune --budget N`. Bad input raises ValueError (smctune.ConfigError).");
  m.def(
      "load_run",
      [](const std::string& path, const py::dict& overrides) { return LoadRun(path, Overrides(overrides)); },
      py::arg("path"), py::arg("overrides") = py::dict(),
      "Loads and validates a simulate config with {key: value} overrides.");
  m.def("simulate", &RunSimulation, py::arg("config") = py::none(), py::arg("gains") = py::none(),
        py::arg("overrides") = py::dict(), py::arg("scenario") = py::none(),
        py::arg("raise_on_failure") = false,
        "One closed-loop run of a simulate config (a path or a Run), with gains ({gain: value}, "
        "a GainSet, or \"FILE[:SET]\" of a gains.json) and {key: value} overrides. Without a "
        "config, a GainSet or gains=\"FILE[:SET]\" runs the report's nominal case of that set "
        "(`scenario`: which tuned scenario). A run that does not finish has its status; with "
        "raise_on_failure it raises smctune.SimulationError. The GIL is released while it runs.");
  m.def("tune", &RunTune, py::arg("config"), py::arg("observer") = py::none(),
        py::arg("threads") = py::none(),
        "Tunes a TuneConfig (load_config) as `smctune tune` does, without files. `observer` "
        "gets a dict per event (stage, evaluation, best). The GIL is released; Ctrl-C "
        "(KeyboardInterrupt) stops it cleanly and returns the best gains so far (interrupted).");
  m.def(
      "resume",
      [](const std::string& folder, py::object threads) {
        std::vector<std::string> args = {"tune", "--resume", folder, "--quiet"};
        if (!threads.is_none()) args.insert(args.end(), {"--set", "tune.threads=" + py::str(threads).cast<std::string>()});
        RaiseOnFailure(Cli(args));
        return LoadGains(folder + "/gains.json");
      },
      py::arg("folder"), py::arg("threads") = py::none(),
      "Continues the interrupted `smctune tune` run in FOLDER from its journal (Ctrl-C stops it "
      "again, resumably) and returns its result.");
  m.def("load_gains", &LoadGains, py::arg("path"), "Reads a gains.json.");
  m.def(
      "report",
      [](const std::string& folder) {
        RaiseOnFailure(Cli({"report", folder, "--quiet"}));
        return folder + "/report.md";
      },
      py::arg("folder"), "Writes FOLDER's report (report.md, report.html, figures) from its gains.json.");
  m.def(
      "check_plant",
      [](const std::string& path, py::object samples, py::object seed) {
        std::vector<std::string> args = {"check-plant", path};
        if (!samples.is_none()) args.insert(args.end(), {"--samples", py::str(samples).cast<std::string>()});
        if (!seed.is_none()) args.insert(args.end(), {"--seed", py::str(seed).cast<std::string>()});
        const CliOutcome c = Cli(args);
        if (c.code == kExitUsage) throw ConfigError(Trimmed(c.err));
        return py::dict(py::arg("ok") = c.code == kExitOk, py::arg("text") = c.out + c.err);
      },
      py::arg("path"), py::arg("samples") = py::none(), py::arg("seed") = py::none(),
      "Checks a plant file numerically (`smctune check-plant`): {'ok': bool, 'text': str}.");
  m.def(
      "plants",
      [] {
        py::list out;
        for (const auto& p : PlantTable()) {
          out.append(py::dict(py::arg("name") = p.name, py::arg("summary") = p.summary,
                              py::arg("kind") = "built-in", py::arg("path") = py::none()));
        }
        for (const auto& path : FindPlantFiles()) {
          const PlantEntry& p = LoadPlantFile(path);
          out.append(py::dict(py::arg("name") = p.name, py::arg("summary") = p.summary,
                              py::arg("kind") = "plant file", py::arg("path") = path));
        }
        return out;
      },
      "The built-in plants and the shipped plant files.");
  m.def(
      "controllers",
      [] {
        py::list out;
        for (const auto& c : ControllerTable()) {
          out.append(py::dict(py::arg("name") = std::string(c.name), py::arg("summary") = std::string(c.summary)));
        }
        return out;
      },
      "The control laws smctune tunes.");
}
