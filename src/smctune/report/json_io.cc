#include "smctune/report/json_io.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "smctune/core/config_error.h"
#include "smctune/core/param_spec.h"
#include "smctune/core/violations.h"

namespace smctune {
namespace {

using nlohmann::ordered_json;

ordered_json ConfigJson(const std::vector<ConfigEntry>& entries) {
  ordered_json config = ordered_json::object();
  for (const auto& e : entries) {
    if (e.numeric) {
      config[e.key] = std::strtod(e.value.c_str(), nullptr);
    } else {
      config[e.key] = e.value;
    }
  }
  return config;
}

// The inverse of ConfigJson.
std::vector<ConfigEntry> ReadConfigJson(const ordered_json& j) {
  std::vector<ConfigEntry> entries;
  for (const auto& [key, value] : j.items()) {
    if (value.is_number()) {
      entries.push_back({key, FormatNumber(value.get<double>()), true});
    } else {
      entries.push_back({key, value.get<std::string>(), false});
    }
  }
  return entries;
}

// JSON has no NaN/inf: write null for a metric that is not defined.
ordered_json Number(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(); }

// {name: value} in the names' order: the gains of gains.json and seed_study.json.
ordered_json NamedGains(const std::vector<std::string>& names, const Gains& gains) {
  ordered_json j = ordered_json::object();
  for (std::size_t i = 0; i < names.size(); ++i) j[names[i]] = gains[static_cast<Eigen::Index>(i)];
  return j;
}

// The values of NamedGains in `names`' order; ConfigError naming `source` and `set` where the
// names differ.
Gains ReadNamedGains(const ordered_json& j, const std::vector<std::string>& names,
                     const std::string& source, const std::string& set) {
  if (j.size() != names.size()) {
    throw ConfigError(source + ": " + set + ": every gain set needs the gains " +
                      JoinNames(names) + ", got " + j.dump());
  }
  Gains g(static_cast<Eigen::Index>(names.size()));
  for (std::size_t i = 0; i < names.size(); ++i) {
    g[static_cast<Eigen::Index>(i)] = j.at(names[i]).get<double>();
  }
  return g;
}

}  // namespace

std::string SmctuneVersion() { return "smctune 0.1.0"; }

namespace {

constexpr const char* kPlantFileKey = "plant.file";

// The document's format_version (absent: 1); a newer one than this build writes is refused.
int FormatVersion(const ordered_json& doc, const std::string& source) {
  if (!doc.contains("format_version")) return 1;
  const auto& v = doc.at("format_version");
  if (!v.is_number_integer() || v.get<long>() < 1 || v.get<long>() > kFormatVersion) {
    throw ConfigError(source + ": format_version = " + v.dump().substr(0, 40) +
                      " violates: this smctune reads format versions 1 to " +
                      std::to_string(kFormatVersion) + " (a newer smctune wrote it?)");
  }
  return v.get<int>();
}

}  // namespace

std::vector<ConfigEntry> StoredInFolder(std::vector<ConfigEntry> entries, const std::string& folder) {
  namespace fs = std::filesystem;
  for (auto& e : entries) {
    if (e.key != kPlantFileKey || e.value.empty()) continue;
    std::error_code ec;
    const fs::path file = fs::absolute(e.value, ec).lexically_normal();
    const fs::path base = fs::absolute(folder, ec).lexically_normal();
    const fs::path relative = file.lexically_relative(base);
    if (!relative.empty()) e.value = relative.generic_string();
  }
  return entries;
}

std::vector<ConfigEntry> ResolveStoredPaths(std::vector<ConfigEntry> entries, int version,
                                            const std::string& source) {
  namespace fs = std::filesystem;
  for (auto& e : entries) {
    if (e.key != kPlantFileKey || e.value.empty() || fs::path(e.value).is_absolute()) continue;
    const fs::path base = version >= 2 ? fs::path(source).parent_path() : fs::path();
    std::error_code ec;
    e.value = fs::absolute(base / e.value, ec).lexically_normal().string();
  }
  return entries;
}

namespace {
ordered_json AccuracyJson(const AccuracyCheck& a);
}  // namespace

std::string SimulationSummaryJson(const std::vector<ConfigEntry>& effective_config,
                                  const Plant& plant, const Controller& controller,
                                  const Gains& gains, const SimulationResult& result,
                                  const TrackingMetrics& metrics, const AccuracyCheck* accuracy) {
  ordered_json doc;
  doc["format_version"] = kFormatVersion;
  doc["status"] = std::string(ToString(result.status));
  doc["message"] = result.message;
  doc["t_reached_s"] = result.t_reached;
  if (!result.cvode_flag.empty()) doc["cvode_flag"] = result.cvode_flag;

  ordered_json gains_json = ordered_json::object();
  for (int i = 0; i < controller.num_gains(); ++i) {
    gains_json[controller.gain_specs()[static_cast<std::size_t>(i)].name] = gains[i];
  }
  doc["gains"] = gains_json;

  ordered_json m;
  m["window_start_s"] = metrics.window.start_s;
  m["window_end_s"] = metrics.window.end_s;
  ordered_json rmse = ordered_json::object();
  const int n = plant.chain_order();
  for (int i = 0; i < plant.num_channels(); ++i) {
    for (int k = 0; k < n; ++k) {
      const SignalInfo s = ErrorSignal(plant.shape().outputs[static_cast<std::size_t>(i)], k);
      rmse[s.name] = {{"value", Number(metrics.error_rmse[static_cast<std::size_t>(i * n + k)])},
                      {"unit", s.unit}};
    }
  }
  m["rmse"] = rmse;
  ordered_json effort = ordered_json::object();
  for (int j = 0; j < plant.num_inputs(); ++j) {
    const auto& in = plant.shape().inputs[static_cast<std::size_t>(j)];
    const auto& e = metrics.effort[static_cast<std::size_t>(j)];
    effort[in.name] = {{"unit", in.unit},
                       {"max_abs", Number(e.max_abs)},
                       {"rms", Number(e.rms)},
                       {"total_variation_per_s", Number(e.total_variation_per_s)},
                       {"saturated_fraction", Number(e.saturated_fraction)},
                       {"command_excess", Number(e.command_excess)},
                       {"command_min", Number(e.command_min)},
                       {"command_max", Number(e.command_max)}};
  }
  m["effort"] = effort;
  doc["metrics"] = m;

  doc["integrator"] = {{"method", std::string(ToString(result.method))},
                       {"choice", result.method_choice}};
  const auto& st = result.stats;
  doc["statistics"] = {{"steps", st.steps},
                       {"rhs_evals", st.rhs_evals},
                       {"jacobian_rhs_evals", st.jacobian_rhs_evals},
                       {"jacobian_evals", st.jacobian_evals},
                       {"error_test_failures", st.error_test_failures},
                       {"nonlinear_iterations", st.nonlinear_iterations},
                       {"nonlinear_failures", st.nonlinear_failures},
                       {"restarts", st.restarts},
                       {"control_samples", st.control_samples},
                       {"max_call_steps", st.max_call_steps},
                       {"bdf_from_s", Number(st.bdf_from_s)},
                       {"output_samples", result.trajectory.num_samples()}};
  if (accuracy != nullptr) doc["accuracy"] = AccuracyJson(*accuracy);
  doc["effective_config"] = ConfigJson(effective_config);
  doc["versions"] = {{"smctune", SmctuneVersion()}, {"sundials", SundialsVersion()}};
  doc["timing"] = {{"wall_time_s", st.wall_time_s}};
  return doc.dump(2) + "\n";
}

namespace {

ordered_json EffortJson(const InputEffort& e) {
  return {{"max_abs", Number(e.max_abs)},
          {"rms", Number(e.rms)},
          {"total_variation_per_s", Number(e.total_variation_per_s)},
          {"saturated_fraction", Number(e.saturated_fraction)},
          {"command_excess", Number(e.command_excess)},
          {"command_excess_fraction", Number(e.command_excess_fraction)}};
}

ordered_json Vector(const std::vector<double>& v) {
  ordered_json a = ordered_json::array();
  for (double x : v) a.push_back(Number(x));
  return a;
}

ordered_json LimitsJson(const EffortLimits& l) {
  return {{"max_abs", Vector(l.max_abs)},
          {"rms", Vector(l.rms)},
          {"total_variation_per_s", Vector(l.total_variation_per_s)},
          {"saturated_fraction", Vector(l.saturated_fraction)},
          {"command_range", Vector(l.command_range)}};
}

ordered_json ValuesJson(const std::map<std::string, double>& values) {
  ordered_json o = ordered_json::object();
  for (const auto& [k, v] : values) o[k] = v;
  return o;
}

ordered_json BreaksJson(const std::vector<LimitBreak>& breaks) {
  ordered_json a = ordered_json::array();
  for (const auto& b : breaks) {
    ordered_json o = {{"member", b.member}, {"input", b.input}, {"limit", b.limit},
                      {"value", Number(b.value)}, {"bound", Number(b.bound)}};
    if (!std::isnan(b.excess)) o["excess"] = Number(b.excess);
    a.push_back(o);
  }
  return a;
}

ordered_json AccuracyJson(const AccuracyCheck& a) {
  return {{"compared", a.compared},
          {"max_relative_difference", Number(a.max_relative_difference)},
          {"member", a.member},
          {"channel", a.channel},
          {"where", a.where},
          {"reference", a.reference},
          {"bound", Number(a.bound)},
          {"flagged", a.flagged},
          {"note", a.note}};
}

ordered_json AdversarialJson(const std::vector<AdversarialRound>& rounds) {
  ordered_json a = ordered_json::array();
  for (const auto& r : rounds) {
    ordered_json findings = ordered_json::array();
    for (const auto& f : r.findings) {
      ordered_json j = {{"gain_set", f.gain_set},
                        {"scenario", f.scenario},
                        {"truth", ValuesJson(f.truth)},
                        {"settings", ValuesJson(f.settings)},
                        {"box", f.box},
                        {"score", Number(f.score)},
                        {"objective", Number(f.objective)},
                        {"rmse", Vector(f.rmse)},
                        {"limit_breaks", BreaksJson(f.breaks)},
                        {"tuning_worst_score", Number(f.tuning_worst)},
                        {"tuning_worst_member", f.tuning_worst_member},
                        {"evaluations", f.evaluations},
                        {"algorithm_status", f.status},
                        {"flagged", f.flagged}};
      if (!f.failure.empty()) j["failure"] = f.failure;
      if (f.accuracy.run) j["accuracy"] = AccuracyJson(f.accuracy);
      findings.push_back(j);
    }
    ordered_json retuned = ordered_json::array();
    for (const auto& t : r.retuned) {
      retuned.push_back({{"gain_set", t.gain_set}, {"cost_before", Number(t.cost_before)},
                         {"cost_after", Number(t.cost_after)}, {"evaluations", t.evaluations}});
    }
    a.push_back({{"round", r.round}, {"tolerance", r.tolerance}, {"findings", findings}, {"added_members", r.added_members},
                 {"retuned", retuned}});
  }
  return a;
}

ordered_json LocalTraceJson(const std::vector<std::pair<long, double>>& trace) {
  ordered_json a = ordered_json::array();
  for (const auto& [evaluations, cost] : trace) a.push_back({evaluations, Number(cost)});
  return a;
}

// The accuracy-effort front; gains by name (the names of the controller's gain sets).
ordered_json ParetoJson(const TuningResult& r) {
  ordered_json points = ordered_json::array();
  for (const auto& p : r.pareto.points) {
    std::vector<std::string> names;
    for (const auto& g : r.gain_sets) {
      if (g.controller == p.controller) names = g.gain_names;
    }
    ordered_json gains = ordered_json::object();
    for (std::size_t i = 0; i < names.size() && i < static_cast<std::size_t>(p.gains.size()); ++i) {
      gains[names[i]] = p.gains[static_cast<Eigen::Index>(i)];
    }
    points.push_back({{"controller", p.controller},
                      {"gain_set", p.gain_set},
                      {"factor", p.factor},
                      {"gains", gains},
                      {"effort", Number(p.effort)},
                      {"worst_score", Number(p.worst_score)},
                      {"worst_rmse", Vector(p.worst_rmse)},
                      {"cost", Number(p.cost)},
                      {"ok", p.ok},
                      {"within_limit", p.within_limit},
                      {"dominated", p.dominated},
                      {"evaluations", p.evaluations},
                      {"accuracy", AccuracyJson(p.accuracy)}});
  }
  ordered_json front = {{"measure", std::string(ToString(r.pareto.measure))},
                        {"reference", r.pareto.reference},
                        {"points", points}};
  // Absent where no factor was skipped (and in documents from before pareto.on_unreached).
  if (!r.pareto.skipped.empty()) {
    ordered_json skipped = ordered_json::array();
    for (const auto& k : r.pareto.skipped) {
      skipped.push_back({{"controller", k.controller},
                         {"factor", k.factor},
                         {"unreached_factor", k.unreached_factor},
                         {"unreached_effort", Number(k.unreached_effort)}});
    }
    front["skipped"] = skipped;
  }
  return front;
}

}  // namespace

// Long (about 100 lines): a flat, field-by-field mirror of TuningResult, kept in one place so
// that ParseTuningResult below can be read against it line by line.
std::string TuningResultJson(const TuningResult& r) {
  ordered_json doc;
  doc["format_version"] = kFormatVersion;
  doc["plant"] = r.plant;
  doc["config_source"] = r.config_source;
  doc["status"] = r.interrupted ? "interrupted" : "complete";
  doc["seed"] = r.seed;
  doc["integrator"] = {{"method", std::string(ToString(r.simulation_method))},
                       {"choice", r.method_choice}};
  ordered_json scenarios = ordered_json::array();
  for (const auto& m : r.members) {
    scenarios.push_back({{"label", m.label},
                         {"scenario", m.scenario},
                         {"truth", ValuesJson(m.truth)},
                         {"settings", ValuesJson(m.settings)},
                         {"window_s", {m.window_s.first, m.window_s.second}},
                         {"normalisation", Vector(m.normalisation)},
                         {"nominal", m.nominal},
                         {"constrained", m.constrained},
                         {"effort_limits", LimitsJson(m.limits)},
                         {"origin", m.origin}});
  }
  doc["scenarios"] = scenarios;
  doc["outputs"] = {{"names", r.output_names}, {"units", r.output_units}};
  doc["inputs"] = {{"names", r.input_names}, {"units", r.input_units}};
  ordered_json sets = ordered_json::array();
  ordered_json timing = ordered_json::object();
  for (const auto& g : r.gain_sets) {
    ordered_json set;
    set["name"] = g.name;
    set["controller"] = g.controller;
    set["gains"] = NamedGains(g.gain_names, g.gains);
    set["gain_units"] = g.gain_units;
    const auto& e = g.evaluation;
    set["ok"] = e.ok;
    set["robust_objective"] = Number(e.cost);
    set["aggregate"] = Number(e.aggregate);
    set["penalty"] = Number(e.penalty);
    set["scenario_score"] = Vector(e.scenario_score);
    ordered_json rmse = ordered_json::array();
    for (const auto& per_channel : e.rmse) rmse.push_back(Vector(per_channel));
    set["scenario_rmse"] = rmse;
    ordered_json effort = ordered_json::array();
    for (const auto& member : e.effort) {
      ordered_json per_input = ordered_json::array();
      for (const auto& u : member) per_input.push_back(EffortJson(u));
      effort.push_back(per_input);
    }
    set["scenario_effort"] = effort;
    set["limit_breaks"] = BreaksJson(e.breaks);
    ordered_json feasible = ordered_json::array();
    for (bool f : FeasibleMembers(e)) feasible.push_back(f);
    set["feasible_members"] = feasible;  // derived from scenario_effort and limit_breaks
    set["requirement_breaks"] = BreaksJson(e.requirement_breaks);
    ordered_json measure = ordered_json::array();
    for (const auto& per_channel : e.measure) measure.push_back(Vector(per_channel));
    set["scenario_measure"] = measure;
    set["failures"] = e.failures;
    if (g.accuracy.run) set["accuracy"] = AccuracyJson(g.accuracy);
    if (g.tuned) {
      set["evaluations"] = g.evaluations;
      set["global"] = {{"algorithm_status", g.global.status},
                       {"evaluations", g.global.evaluations},
                       {"cost", Number(g.global.cost)},
                       {"best_cost_trace", Vector(g.global.trace.best_cost)}};
      if (g.global.runs.size() > 1) {  // an exploration or restarts: every run, in order
        ordered_json runs = ordered_json::array();
        for (const auto& run : g.global.runs) {
          runs.push_back({{"algorithm", run.algorithm},
                          {"seed", run.seed},
                          {"evaluations", run.evaluations},
                          {"cost", Number(run.cost)},
                          {"algorithm_status", run.status}});
        }
        set["global"]["runs"] = runs;
      }
      if (g.local_run) {
        set["local"] = {{"start_cost", Number(g.local.start_cost)},
                        {"final_cost", Number(g.local.final_cost)},
                        {"accepted", g.local.accepted},
                        {"relative_improvement",
                         Number((g.local.start_cost - g.local.final_cost) / g.local.start_cost)},
                        {"iterations", g.local.iterations},
                        {"evaluations", g.local.evaluations},
                        {"message", g.local.message},
                        {"cost_trace", LocalTraceJson(g.local.trace)}};
        if (g.local_starts.size() > 1) {  // local.starts > 1: every start, best candidate first
          ordered_json starts = ordered_json::array();
          for (const auto& st : g.local_starts) {
            starts.push_back({{"start_cost", Number(st.start_cost)},
                              {"final_cost", Number(st.final_cost)},
                              {"evaluations", st.evaluations},
                              {"accepted", st.accepted}});
          }
          set["local"]["starts"] = starts;
        }
      }
      if (!g.searches.empty()) {  // tune.searches > 1: every search, in order
        ordered_json searches = ordered_json::array();
        for (const auto& sr : g.searches) {
          ordered_json run = {{"seed", sr.seed}};
          if (sr.budget > 0) run["budget"] = sr.budget;  // not recorded before format 2
          run["evaluations"] = sr.evaluations;
          run["global_cost"] = Number(sr.global_cost);
          run["cost"] = Number(sr.cost);
          searches.push_back(run);
        }
        set["searches"] = {{"runs", searches},
                           {"chosen", g.chosen_search},
                           {"agreeing", g.agreement.agreeing},
                           {"tolerance", Number(g.agreement.tolerance)},
                           {"spread", Number(g.agreement.spread)},
                           {"agreed", g.agreement.reached}};
      }
      if (g.polish.run) {
        set["polish"] = {{"algorithm", g.polish.algorithm},
                         {"start_cost", Number(g.polish.start_cost)},
                         {"final_cost", Number(g.polish.final_cost)},
                         {"accepted", g.polish.accepted},
                         {"evaluations", g.polish.evaluations},
                         {"status", g.polish.status}};
      }
      if (g.sensitivity_run) {
        const auto& s = g.sensitivity;
        ordered_json log_sensitivity = ordered_json::object();
        for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
          log_sensitivity[g.gain_names[i]] = Number(s.log_sensitivity[static_cast<Eigen::Index>(i)]);
        }
        ordered_json directions = ordered_json::array();
        for (int d : s.poorly_determined) {
          ordered_json direction = ordered_json::object();
          for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
            direction[g.gain_names[i]] = s.directions(static_cast<Eigen::Index>(i), d);
          }
          directions.push_back({{"singular_value", s.singular_values[d]}, {"direction_in_ln_g", direction}});
        }
        set["sensitivity"] = {
            {"cost", Number(s.cost)},
            {"d_ln_cost_d_ln_gain", log_sensitivity},
            {"singular_values_of_dr_d_ln_g",
             Vector(std::vector<double>(s.singular_values.data(),
                                        s.singular_values.data() + s.singular_values.size()))},
            {"condition_number", Number(s.condition_number)},
            {"poorly_determined", directions}};
      }
      timing[g.name + "_wall_time_s"] = g.wall_time_s;
      if (!g.runs.empty()) {
        ordered_json runs = ordered_json::array();
        for (const auto& s : g.runs) {
          runs.push_back({{"settings", s.settings},
                          {"ok", s.ok},
                          {"ok_s", s.ok_s},
                          {"failed", s.failed},
                          {"failed_s", s.failed_s},
                          {"failed_max_s", s.failed_max_s},
                          {"abandoned", s.abandoned},
                          {"abandoned_s", s.abandoned_s}});
        }
        timing[g.name + "_runs"] = runs;
      }
    }
    sets.push_back(set);
  }
  doc["gain_sets"] = sets;
  doc["adversarial"] = AdversarialJson(r.adversarial);
  if (!r.pareto.points.empty()) doc["pareto"] = ParetoJson(r);
  doc["effective_config"] = ConfigJson(r.effective_config);
  doc["versions"] = {{"smctune", SmctuneVersion()},
                     {"sundials", SundialsVersion()},
                     {"nlopt", NloptVersion()},
                     {"ceres", CeresVersion()}};
  timing["total_wall_time_s"] = r.wall_time_s;
  // Absent from documents written before the phases were timed (their tuning_s is 0).
  if (r.phase_wall_time.tuning_s > 0) {
    timing["phases_s"] = {{"tuning", r.phase_wall_time.tuning_s},
                          {"adversarial", r.phase_wall_time.adversarial_s},
                          {"accuracy_guard", r.phase_wall_time.accuracy_s},
                          {"pareto", r.phase_wall_time.pareto_s}};
  }
  doc["timing"] = timing;
  return doc.dump(2) + "\n";
}

// ---- Reading gains.json back (smctune report) ------------------------------------------------

namespace {

double ReadNumber(const ordered_json& j) {
  return j.is_null() ? std::nan("") : j.get<double>();
}

std::vector<double> ReadVector(const ordered_json& j) {
  std::vector<double> v;
  for (const auto& x : j) v.push_back(ReadNumber(x));
  return v;
}

InputEffort ReadEffort(const ordered_json& j) {
  InputEffort e{ReadNumber(j.at("max_abs")), ReadNumber(j.at("rms")),
                ReadNumber(j.at("total_variation_per_s")), ReadNumber(j.at("saturated_fraction"))};
  e.command_excess = ReadNumber(j.at("command_excess"));
  e.command_excess_fraction = ReadNumber(j.at("command_excess_fraction"));
  // command_min/max are not stored (the report recomputes them from its trajectories).
  e.command_min = e.command_max = std::nan("");
  return e;
}

EffortLimits ReadLimits(const ordered_json& j) {
  return {ReadVector(j.at("max_abs")), ReadVector(j.at("rms")),
          ReadVector(j.at("total_variation_per_s")), ReadVector(j.at("saturated_fraction")),
          ReadVector(j.at("command_range"))};
}

std::map<std::string, double> ReadValues(const ordered_json& j) {
  return j.get<std::map<std::string, double>>();
}

std::vector<LimitBreak> ReadBreaks(const ordered_json& j) {
  std::vector<LimitBreak> breaks;
  for (const auto& b : j) {
    LimitBreak k{b.at("member").get<int>(), b.at("input").get<int>(),
                 b.at("limit").get<std::string>(), ReadNumber(b.at("value")),
                 ReadNumber(b.at("bound"))};
    if (b.contains("excess")) k.excess = ReadNumber(b.at("excess"));
    breaks.push_back(k);
  }
  return breaks;
}

// gains.json written before the guard counted and placed its comparisons has no "compared" and
// "where": they read as 0 and "".
AccuracyCheck ReadAccuracy(const ordered_json& a) {
  AccuracyCheck c;
  c.run = true;
  c.compared = a.value("compared", 0);
  c.max_relative_difference = ReadNumber(a.at("max_relative_difference"));
  c.member = a.at("member").get<int>();
  c.channel = a.at("channel").get<int>();
  c.where = a.value("where", "");
  c.reference = a.at("reference").get<std::string>();
  c.bound = ReadNumber(a.at("bound"));
  c.flagged = a.at("flagged").get<bool>();
  c.note = a.at("note").get<std::string>();
  return c;
}

std::vector<AdversarialRound> ReadAdversarial(const ordered_json& j) {
  std::vector<AdversarialRound> rounds;
  for (const auto& r : j) {
    AdversarialRound round;
    round.round = r.at("round").get<int>();
    round.tolerance = r.at("tolerance").get<double>();
    for (const auto& f : r.at("findings")) {
      AdversaryFinding a;
      a.gain_set = f.at("gain_set").get<std::string>();
      a.scenario = f.at("scenario").get<std::string>();
      a.truth = ReadValues(f.at("truth"));
      a.settings = ReadValues(f.at("settings"));
      a.box = f.at("box").get<std::vector<std::string>>();
      a.score = ReadNumber(f.at("score"));
      a.objective = ReadNumber(f.at("objective"));
      a.rmse = ReadVector(f.at("rmse"));
      a.breaks = ReadBreaks(f.at("limit_breaks"));
      a.tuning_worst = ReadNumber(f.at("tuning_worst_score"));
      a.tuning_worst_member = f.at("tuning_worst_member").get<std::string>();
      a.evaluations = f.at("evaluations").get<long>();
      a.status = f.at("algorithm_status").get<std::string>();
      a.flagged = f.at("flagged").get<bool>();
      a.failure = f.value("failure", "");
      if (f.contains("accuracy")) a.accuracy = ReadAccuracy(f.at("accuracy"));
      round.findings.push_back(std::move(a));
    }
    round.added_members = r.at("added_members").get<std::vector<std::string>>();
    for (const auto& t : r.at("retuned")) {
      round.retuned.push_back({t.at("gain_set").get<std::string>(), ReadNumber(t.at("cost_before")),
                               ReadNumber(t.at("cost_after")), t.at("evaluations").get<long>()});
    }
    rounds.push_back(std::move(round));
  }
  return rounds;
}

GainSetResult ReadGainSet(const ordered_json& j) {
  GainSetResult g;
  g.name = j.at("name").get<std::string>();
  g.controller = j.at("controller").get<std::string>();
  const auto& gains = j.at("gains");
  g.gains.resize(static_cast<Eigen::Index>(gains.size()));
  Eigen::Index i = 0;
  for (const auto& [name, value] : gains.items()) {
    g.gain_names.push_back(name);
    g.gains[i++] = value.get<double>();
  }
  g.gain_units = j.at("gain_units").get<std::vector<std::string>>();
  auto& e = g.evaluation;
  e.ok = j.at("ok").get<bool>();
  e.cost = ReadNumber(j.at("robust_objective"));
  e.aggregate = ReadNumber(j.at("aggregate"));
  e.penalty = ReadNumber(j.at("penalty"));
  e.scenario_score = ReadVector(j.at("scenario_score"));
  for (const auto& per_channel : j.at("scenario_rmse")) e.rmse.push_back(ReadVector(per_channel));
  for (const auto& member : j.at("scenario_effort")) {
    std::vector<InputEffort> per_input;
    for (const auto& u : member) per_input.push_back(ReadEffort(u));
    e.effort.push_back(std::move(per_input));
  }
  e.breaks = ReadBreaks(j.at("limit_breaks"));
  e.requirement_breaks = ReadBreaks(j.at("requirement_breaks"));
  for (const auto& per_channel : j.at("scenario_measure")) e.measure.push_back(ReadVector(per_channel));
  e.failures = j.at("failures").get<std::vector<std::string>>();
  if (j.contains("accuracy")) g.accuracy = ReadAccuracy(j.at("accuracy"));
  if (!j.contains("global")) return g;
  g.tuned = true;
  g.evaluations = j.at("evaluations").get<long>();
  const auto& global = j.at("global");
  g.global.status = global.at("algorithm_status").get<std::string>();
  g.global.evaluations = global.at("evaluations").get<long>();
  g.global.cost = ReadNumber(global.at("cost"));
  g.global.trace.best_cost = ReadVector(global.at("best_cost_trace"));
  if (global.contains("runs")) {
    for (const auto& run : global.at("runs")) {
      g.global.runs.push_back({run.at("algorithm").get<std::string>(), run.at("seed").get<unsigned>(),
                               run.at("evaluations").get<long>(),
                               ReadNumber(run.at("cost")),
                               run.at("algorithm_status").get<std::string>()});
    }
  }
  if (j.contains("local")) {
    const auto& local = j.at("local");
    g.local_run = true;
    g.local.start_cost = ReadNumber(local.at("start_cost"));
    g.local.final_cost = ReadNumber(local.at("final_cost"));
    g.local.accepted = local.at("accepted").get<bool>();
    g.local.iterations = local.at("iterations").get<int>();
    g.local.evaluations = local.at("evaluations").get<long>();
    g.local.message = local.at("message").get<std::string>();
    for (const auto& point : local.value("cost_trace", ordered_json::array())) {
      g.local.trace.emplace_back(point.at(0).get<long>(), ReadNumber(point.at(1)));
    }
    for (const auto& st : local.value("starts", ordered_json::array())) {
      g.local_starts.push_back({ReadNumber(st.at("start_cost")), ReadNumber(st.at("final_cost")),
                                st.at("evaluations").get<long>(), st.at("accepted").get<bool>()});
    }
  }
  if (j.contains("searches")) {
    const auto& sr = j.at("searches");
    for (const auto& run : sr.at("runs")) {
      g.searches.push_back({run.at("seed").get<unsigned>(), run.value("budget", 0L),
                            run.at("evaluations").get<long>(), ReadNumber(run.at("global_cost")),
                            ReadNumber(run.at("cost"))});
    }
    g.chosen_search = sr.at("chosen").get<int>();
    g.agreement.agreeing = sr.at("agreeing").get<int>();
    g.agreement.tolerance = ReadNumber(sr.at("tolerance"));
    g.agreement.spread = ReadNumber(sr.at("spread"));
    g.agreement.reached = sr.at("agreed").get<bool>();
  }
  if (j.contains("polish")) {
    const auto& p = j.at("polish");
    g.polish.run = true;
    g.polish.algorithm = p.at("algorithm").get<std::string>();
    g.polish.start_cost = ReadNumber(p.at("start_cost"));
    g.polish.final_cost = ReadNumber(p.at("final_cost"));
    g.polish.accepted = p.at("accepted").get<bool>();
    g.polish.evaluations = p.at("evaluations").get<long>();
    g.polish.status = p.at("status").get<std::string>();
  }
  if (j.contains("sensitivity")) {
    const auto& s = j.at("sensitivity");
    auto& r = g.sensitivity;
    g.sensitivity_run = true;
    r.cost = ReadNumber(s.value("cost", ordered_json(g.evaluation.cost)));
    const auto n = static_cast<Eigen::Index>(g.gain_names.size());
    r.log_sensitivity.resize(n);
    for (Eigen::Index k = 0; k < n; ++k) {
      r.log_sensitivity[k] = ReadNumber(s.at("d_ln_cost_d_ln_gain").at(g.gain_names[static_cast<std::size_t>(k)]));
    }
    const auto sv = ReadVector(s.at("singular_values_of_dr_d_ln_g"));
    r.singular_values = Eigen::Map<const Eigen::VectorXd>(sv.data(), static_cast<Eigen::Index>(sv.size()));
    r.condition_number = s.at("condition_number").is_null() ? HUGE_VAL : s.at("condition_number").get<double>();
    // Only the poorly determined directions are stored; the others stay zero columns.
    r.directions = Eigen::MatrixXd::Zero(n, r.singular_values.size());
    for (const auto& d : s.at("poorly_determined")) {
      const double value = d.at("singular_value").get<double>();
      int index = 0;
      while (index < r.singular_values.size() && r.singular_values[index] != value) ++index;
      SMCTUNE_CHECK(index < r.singular_values.size());
      r.poorly_determined.push_back(index);
      for (Eigen::Index k = 0; k < n; ++k) {
        r.directions(k, index) =
            d.at("direction_in_ln_g").at(g.gain_names[static_cast<std::size_t>(k)]).get<double>();
      }
    }
  }
  return g;
}

}  // namespace

TuningResult ParseTuningResult(const std::string& text, const std::string& source) {
  TuningResult r;
  try {
    const ordered_json doc = ordered_json::parse(text);
    const int version = FormatVersion(doc, source);
    r.plant = doc.at("plant").get<std::string>();
    r.config_source = doc.value("config_source", "");
    r.interrupted = doc.at("status").get<std::string>() == "interrupted";
    r.seed = doc.at("seed").get<unsigned>();
    for (const auto& s : doc.at("scenarios")) {
      MemberRecord m;
      m.label = s.at("label").get<std::string>();
      m.scenario = s.at("scenario").get<std::string>();
      m.truth = ReadValues(s.at("truth"));
      m.settings = ReadValues(s.at("settings"));
      m.window_s = {s.at("window_s").at(0).get<double>(), s.at("window_s").at(1).get<double>()};
      m.normalisation = ReadVector(s.at("normalisation"));
      m.nominal = s.at("nominal").get<bool>();
      m.constrained = s.at("constrained").get<bool>();
      m.limits = ReadLimits(s.at("effort_limits"));
      m.origin = s.at("origin").get<std::string>();
      r.members.push_back(std::move(m));
    }
    r.output_names = doc.at("outputs").at("names").get<std::vector<std::string>>();
    r.output_units = doc.at("outputs").at("units").get<std::vector<std::string>>();
    r.input_names = doc.at("inputs").at("names").get<std::vector<std::string>>();
    r.input_units = doc.at("inputs").at("units").get<std::vector<std::string>>();
    for (const auto& g : doc.at("gain_sets")) r.gain_sets.push_back(ReadGainSet(g));
    r.adversarial = ReadAdversarial(doc.at("adversarial"));
    if (doc.contains("pareto")) {
      const auto& front = doc.at("pareto");
      r.pareto.measure = ParseName<EffortMeasure>(front.at("measure").get<std::string>(), "pareto.measure");
      r.pareto.reference = front.at("reference").get<std::string>();
      for (const auto& j : front.at("points")) {
        ParetoPoint p;
        p.controller = j.at("controller").get<std::string>();
        p.gain_set = j.at("gain_set").get<std::string>();
        p.factor = j.at("factor").get<double>();
        const auto& gains = j.at("gains");
        p.gains.resize(static_cast<Eigen::Index>(gains.size()));
        Eigen::Index i = 0;
        for (const auto& [name, value] : gains.items()) p.gains[i++] = value.get<double>();
        p.effort = ReadNumber(j.at("effort"));
        p.worst_score = ReadNumber(j.at("worst_score"));
        p.worst_rmse = ReadVector(j.at("worst_rmse"));
        p.cost = ReadNumber(j.at("cost"));
        p.ok = j.at("ok").get<bool>();
        p.within_limit = j.at("within_limit").get<bool>();
        p.dominated = j.at("dominated").get<bool>();
        p.evaluations = j.at("evaluations").get<long>();
        p.accuracy = ReadAccuracy(j.at("accuracy"));
        r.pareto.points.push_back(std::move(p));
      }
      for (const auto& j : front.value("skipped", ordered_json::array())) {
        r.pareto.skipped.push_back({j.at("controller").get<std::string>(),
                                    j.at("factor").get<double>(),
                                    j.at("unreached_factor").get<double>(),
                                    ReadNumber(j.at("unreached_effort"))});
      }
    }
    r.effective_config =
        ResolveStoredPaths(ReadConfigJson(doc.at("effective_config")), version, source);
    // "integrator" is absent before simulation.method = auto: the configured method then.
    std::string method;
    for (const auto& e : r.effective_config) {
      if (e.key == "simulation.method") method = e.value;
    }
    if (doc.contains("integrator")) {
      method = doc.at("integrator").at("method").get<std::string>();
      r.method_choice = doc.at("integrator").at("choice").get<std::string>();
    }
    if (!method.empty()) r.simulation_method = ParseName<IntegrationMethod>(method, "integrator.method");
    const auto& timing = doc.at("timing");
    r.wall_time_s = timing.value("total_wall_time_s", 0.0);
    for (auto& g : r.gain_sets) {
      g.wall_time_s = timing.value(g.name + "_wall_time_s", 0.0);
      if (!timing.contains(g.name + "_runs")) continue;  // absent before runs were counted
      for (const auto& s : timing.at(g.name + "_runs")) {
        RunStatistics runs;
        runs.settings = s.at("settings").get<std::string>();
        runs.ok = s.at("ok").get<long>();
        runs.ok_s = s.at("ok_s").get<double>();
        runs.failed = s.at("failed").get<long>();
        runs.failed_s = s.at("failed_s").get<double>();
        runs.failed_max_s = s.at("failed_max_s").get<double>();
        runs.abandoned = s.at("abandoned").get<long>();
        runs.abandoned_s = s.at("abandoned_s").get<double>();
        g.runs.push_back(std::move(runs));
      }
    }
    if (timing.contains("phases_s")) {  // absent before the phases were timed
      const auto& phases = timing.at("phases_s");
      r.phase_wall_time.tuning_s = phases.value("tuning", 0.0);
      r.phase_wall_time.adversarial_s = phases.value("adversarial", 0.0);
      r.phase_wall_time.accuracy_s = phases.value("accuracy_guard", 0.0);
      r.phase_wall_time.pareto_s = phases.value("pareto", 0.0);
    }
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(source + ": not a gains.json written by smctune tune: " + e.what());
  }
  return r;
}

// ---- The tuning journal (journal_file.h) ----------------------------------------------------

namespace {

ordered_json PointJson(const Eigen::VectorXd& x) {
  ordered_json a = ordered_json::array();
  for (Eigen::Index i = 0; i < x.size(); ++i) a.push_back(x[i]);
  return a;
}

Eigen::VectorXd ReadPoint(const ordered_json& j) {
  Eigen::VectorXd x(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) x[static_cast<Eigen::Index>(i)] = j.at(i).get<double>();
  return x;
}

constexpr const char* kJournalTypes[] = {"header", "cost", "local_start", "stage"};


}  // namespace

std::string SeedStudyJson(const SeedStudyResult& study, const std::string& config_source,
                          const std::vector<ConfigEntry>& effective_config) {
  ordered_json doc;
  doc["format_version"] = kFormatVersion;
  doc["plant"] = study.plant;
  doc["config_source"] = config_source;
  doc["status"] = study.interrupted ? "interrupted" : "complete";
  doc["seeds"] = study.seeds;
  doc["global_evaluations"] = study.global_evaluations;
  doc["reference_global_evaluations"] = study.reference_global_evaluations;
  ordered_json sets = ordered_json::array();
  for (const auto& s : study.sets) {
    ordered_json set = {{"name", s.name},
                        {"costs", Vector(s.costs)},
                        {"evaluations", s.evaluations},
                        {"global_evaluations", s.global_evaluations}};
    if (!s.gains.empty()) {
      ordered_json gains = ordered_json::array();
      for (const auto& g : s.gains) gains.push_back(NamedGains(s.gain_names, g));
      set["gains"] = gains;
    }
    if (!s.accuracy.empty()) {
      ordered_json checks = ordered_json::array();
      for (const auto& a : s.accuracy) checks.push_back(AccuracyJson(a));
      set["accuracy"] = checks;
    }
    if (s.reference_evaluations > 0) {
      set["reference_cost"] = Number(s.reference_cost);
      set["reference_evaluations"] = s.reference_evaluations;
      set["reference_global_evaluations"] = s.reference_global_evaluations;
      if (s.reference_gains.size() > 0) {
        set["reference_gains"] = NamedGains(s.gain_names, s.reference_gains);
      }
      if (s.reference_accuracy.run) set["reference_accuracy"] = AccuracyJson(s.reference_accuracy);
    }
    if (!s.costs.empty()) {
      set["best_known"] = Number(s.best());
      set["spread"] = Number(s.spread());
      set["worst_gap"] = Number(s.worst_gap());
    }
    sets.push_back(set);
  }
  doc["gain_sets"] = sets;
  doc["timing"] = {{"wall_time_s", study.wall_time_s}};
  doc["versions"] = {{"smctune", SmctuneVersion()}};
  doc["effective_config"] = ConfigJson(effective_config);
  return doc.dump(2) + "\n";
}

StoredSeedStudy ParseSeedStudy(const std::string& text, const std::string& source) {
  StoredSeedStudy stored;
  try {
    const ordered_json doc = ordered_json::parse(text);
    const int version = FormatVersion(doc, source);
    SeedStudyResult& r = stored.study;
    stored.config_source = doc.at("config_source").get<std::string>();
    stored.effective_config =
        ResolveStoredPaths(ReadConfigJson(doc.at("effective_config")), version, source);
    r.plant = doc.at("plant").get<std::string>();
    r.interrupted = doc.at("status").get<std::string>() == "interrupted";
    r.seeds = doc.at("seeds").get<std::vector<unsigned>>();
    r.global_evaluations = doc.at("global_evaluations").get<long>();
    r.reference_global_evaluations = doc.at("reference_global_evaluations").get<long>();
    for (const auto& j : doc.at("gain_sets")) {
      SeedStudySet s;
      s.name = j.at("name").get<std::string>();
      for (const auto& c : j.at("costs")) s.costs.push_back(ReadNumber(c));
      s.evaluations = j.at("evaluations").get<std::vector<long>>();
      s.global_evaluations = j.contains("global_evaluations")
                                 ? j.at("global_evaluations").get<long>()
                                 : r.global_evaluations;
      s.reference_global_evaluations = j.contains("reference_global_evaluations")
                                           ? j.at("reference_global_evaluations").get<long>()
                                           : r.reference_global_evaluations;
      if (j.contains("gains")) {  // a study written before the gains were recorded has none
        const auto& all = j.at("gains");
        for (const auto& [name, value] : all.at(0).items()) s.gain_names.push_back(name);
        for (const auto& g : all) s.gains.push_back(ReadNamedGains(g, s.gain_names, source, s.name));
        if (s.gains.size() != r.seeds.size()) {
          throw ConfigError(source + ": " + s.name + " has " + std::to_string(s.gains.size()) +
                            " gain sets for " + std::to_string(r.seeds.size()) + " seeds");
        }
      }
      if (j.contains("accuracy")) {
        for (const auto& a : j.at("accuracy")) s.accuracy.push_back(ReadAccuracy(a));
      }
      if (j.contains("reference_cost")) {
        s.reference_cost = ReadNumber(j.at("reference_cost"));
        s.reference_evaluations = j.at("reference_evaluations").get<long>();
        if (j.contains("reference_gains")) {
          s.reference_gains = ReadNamedGains(j.at("reference_gains"), s.gain_names, source, s.name);
        }
        if (j.contains("reference_accuracy")) {
          s.reference_accuracy = ReadAccuracy(j.at("reference_accuracy"));
        }
      }
      if (s.costs.size() != r.seeds.size() || s.evaluations.size() != r.seeds.size() ||
          !(s.accuracy.empty() || s.accuracy.size() == r.seeds.size())) {
        throw ConfigError(source + ": " + s.name + " has " + std::to_string(s.costs.size()) +
                          " costs for " + std::to_string(r.seeds.size()) + " seeds");
      }
      r.sets.push_back(std::move(s));
    }
    r.wall_time_s = doc.at("timing").value("wall_time_s", 0.0);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(source + ": not a seed_study.json written by smctune seed-study: " + e.what());
  }
  return stored;
}

std::string JournalLineJson(const JournalLine& line) {
  ordered_json j;
  j["type"] = kJournalTypes[static_cast<int>(line.type)];
  switch (line.type) {
    case JournalLine::Type::kHeader: {
      j["format_version"] = kFormatVersion;
      j["smctune"] = line.header.version;
      j["config_source"] = line.header.config_source;
      ordered_json entries = ordered_json::array();  // exactly as read: [key, value, numeric]
      for (const auto& e : line.header.effective_config) entries.push_back({e.key, e.value, e.numeric});
      j["effective_config"] = entries;
      const JournalInputs& in = line.header.inputs;
      if (in.recorded) {
        j["inputs"] = {{"smctune", in.smctune},
                       {"sundials", in.sundials},
                       {"nlopt", in.nlopt},
                       {"ceres", in.ceres},
                       {"plant_file", in.plant_file},
                       {"plant_file_crc32", in.plant_file_crc32}};
      }
      break;
    }
    case JournalLine::Type::kCost:
      j["context"] = line.context;
      j["x"] = PointJson(line.x);
      j["cost"] = line.cost.cost;  // finite by LeastSquaresObjective's contract
      j["ok"] = line.cost.ok;
      j["member_scores"] = Vector(line.scores);
      break;
    case JournalLine::Type::kLocalStart: {
      const LocalRefineResult& r = line.local.result;
      j["context"] = line.context;
      j["start"] = PointJson(line.x);
      j["result"] = {{"x", PointJson(r.x)},
                     {"start_cost", r.start_cost},
                     {"final_cost", r.final_cost},
                     {"accepted", r.accepted},
                     {"iterations", r.iterations},
                     {"evaluations", r.evaluations},
                     {"message", r.message},
                     {"evaluation_failed", r.evaluation_failed},
                     {"fallback", r.fallback},
                     {"trace", LocalTraceJson(r.trace)}};
      j["objective_evaluations"] = line.local.objective_evaluations;
      j["best_cost"] = line.local.best_cost;
      break;
    }
    case JournalLine::Type::kStage:
      j["controller"] = line.context;
      j["event"] = line.event;
      break;
  }
  return j.dump();
}

JournalLine ParseJournalLine(const std::string& text) {
  JournalLine line;
  try {
    const ordered_json j = ordered_json::parse(text);
    const std::string type = j.at("type").get<std::string>();
    int t = 0;
    while (t < 4 && type != kJournalTypes[t]) ++t;
    if (t == 4) throw ConfigError("unknown type \"" + type + "\"");
    line.type = static_cast<JournalLine::Type>(t);
    switch (line.type) {
      case JournalLine::Type::kHeader:
        line.header.format_version = FormatVersion(j, "the journal");
        line.header.version = j.at("smctune").get<std::string>();
        line.header.config_source = j.at("config_source").get<std::string>();
        for (const auto& e : j.at("effective_config")) {
          line.header.effective_config.push_back(
              {e.at(0).get<std::string>(), e.at(1).get<std::string>(), e.at(2).get<bool>()});
        }
        if (j.contains("inputs")) {  // absent in journals written before they were recorded
          const auto& in = j.at("inputs");
          JournalInputs& inputs = line.header.inputs;
          inputs.recorded = true;
          inputs.smctune = in.at("smctune").get<std::string>();
          inputs.sundials = in.at("sundials").get<std::string>();
          inputs.nlopt = in.at("nlopt").get<std::string>();
          inputs.ceres = in.at("ceres").get<std::string>();
          inputs.plant_file = in.at("plant_file").get<std::string>();
          inputs.plant_file_crc32 = in.at("plant_file_crc32").get<std::string>();
        }
        break;
      case JournalLine::Type::kCost:
        line.context = j.at("context").get<std::string>();
        line.x = ReadPoint(j.at("x"));
        line.cost = {j.at("cost").get<double>(), j.at("ok").get<bool>()};
        line.scores = ReadVector(j.at("member_scores"));
        break;
      case JournalLine::Type::kLocalStart: {
        line.context = j.at("context").get<std::string>();
        line.x = ReadPoint(j.at("start"));
        const auto& r = j.at("result");
        LocalRefineResult& out = line.local.result;
        out.x = ReadPoint(r.at("x"));
        out.start_cost = r.at("start_cost").get<double>();
        out.final_cost = r.at("final_cost").get<double>();
        out.accepted = r.at("accepted").get<bool>();
        out.iterations = r.at("iterations").get<int>();
        out.evaluations = r.at("evaluations").get<long>();
        out.message = r.at("message").get<std::string>();
        out.evaluation_failed = r.at("evaluation_failed").get<bool>();
        out.fallback = r.at("fallback").get<std::string>();
        for (const auto& point : r.at("trace")) {
          out.trace.emplace_back(point.at(0).get<long>(), ReadNumber(point.at(1)));
        }
        line.local.objective_evaluations = j.at("objective_evaluations").get<long>();
        line.local.best_cost = j.at("best_cost").get<double>();
        break;
      }
      case JournalLine::Type::kStage:
        line.context = j.at("controller").get<std::string>();
        line.event = j.at("event").get<std::string>();
        break;
    }
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(e.what());
  }
  return line;
}

}  // namespace smctune
