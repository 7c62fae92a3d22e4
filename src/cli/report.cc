#include "src/cli/report.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <ostream>
#include <sstream>

#include "src/core/atomic_file.h"
#include "src/core/config_error.h"
#include "src/objective/metrics.h"
#include "src/report/gnuplot.h"
#include "src/report/trajectory_csv.h"
#include "src/sim/simulate.h"

namespace smctune {
namespace {

constexpr int kMaxFigurePoints = 2001;        // per series; the trajectory grid is decimated
constexpr double kStationarySensitivity = 0.05;  // |d ln J / d ln g| below this: stationary
constexpr double kCollinearComponent = 0.3;   // |component| of a direction that "involves" a gain
constexpr double kCostRise = 0.01;            // the cost rise the direction factors refer to

std::string Sig(double v, int digits = 4) {
  return std::isfinite(v) ? FormatSignificant(v, digits) : std::string("—");
}

std::string Percent(double fraction) { return FormatFixed(100 * fraction, 1) + " %"; }

// One gain set of gains.json, rebuilt for simulation.
struct GainSetRun {
  const GainSetReport* report = nullptr;
  std::unique_ptr<Controller> controller;
  std::string color;
  int dash = 1;
};

// Line styles: a controller has one colour, published sets are dashed, tuned ones solid.
void AssignStyle(GainSetRun* run, int index) {
  static const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"};
  const std::string& c = run->report->controller;
  run->color = c == "intsmc" ? kPalette[0] : c == "ntsmc" ? kPalette[1] : kPalette[2 + index % 3];
  run->dash = run->report->tuned ? 1 : 2;
}

std::vector<GainSetRun> RebuildGainSets(const TuneConfig& config, const TuneReport& tuned) {
  std::vector<GainSetRun> runs;
  for (const auto& g : tuned.gain_sets) {
    GainSetRun r;
    r.report = &g;
    r.controller = MakeTuningController(config, g.controller);
    const auto& specs = r.controller->gain_specs();
    bool same = specs.size() == g.gain_names.size();
    for (std::size_t i = 0; same && i < specs.size(); ++i) same = specs[i].name == g.gain_names[i];
    if (!same) {
      throw ConfigError("gains.json: gain set " + g.name + " does not list the gains of " +
                        g.controller + " in their order (" + JoinNames(g.gain_names) + ")");
    }
    AssignStyle(&r, static_cast<int>(runs.size()));
    runs.push_back(std::move(r));
  }
  return runs;
}

// ---- Figures ---------------------------------------------------------------------------------

// Builds a figure over a time grid shared by several gain sets' trajectories (which may end early
// when a run failed: the missing samples are NaN).
class TimeFigure {
 public:
  TimeFigure(std::string name, std::string title, const std::vector<SimulationResult>& results)
      : results_(results) {
    figure_.name = std::move(name);
    figure_.title = std::move(title);
    Eigen::Index longest = 0;
    for (const auto& r : results) longest = std::max(longest, r.trajectory.num_samples());
    const auto* grid = &results.front().trajectory.time;
    for (const auto& r : results) {
      if (r.trajectory.num_samples() == longest) grid = &r.trajectory.time;
    }
    stride_ = std::max<Eigen::Index>(1, (longest - 1 + kMaxFigurePoints - 2) / (kMaxFigurePoints - 1));
    for (Eigen::Index k = 0; k < longest; k += stride_) rows_.push_back(k);
    std::vector<double> time;
    for (auto k : rows_) time.push_back((*grid)[k]);
    Add("t_s", std::move(time));
  }
  // A column from one trajectory's matrix column (NaN past its end).
  int AddColumn(const std::string& name, std::size_t run, const Eigen::MatrixXd Trajectory::*matrix,
                Eigen::Index column) {
    return AddSignal(name, run, [&](const Trajectory& t, Eigen::Index k) { return (t.*matrix)(k, column); });
  }
  // A column computed from one trajectory's sample k.
  template <typename Fn>
  int AddSignal(const std::string& name, std::size_t run, Fn&& value) {
    const Trajectory& t = results_[run].trajectory;
    std::vector<double> v;
    for (auto k : rows_) v.push_back(k < t.num_samples() ? value(t, k) : std::nan(""));
    return Add(name, std::move(v));
  }
  void AddPanel(PlotPanel panel) { figure_.panels.push_back(std::move(panel)); }
  Figure& figure() { return figure_; }

 private:
  int Add(const std::string& name, std::vector<double> v) {
    figure_.column_names.push_back(name);
    figure_.columns.push_back(std::move(v));
    return static_cast<int>(figure_.columns.size()) - 1;
  }
  const std::vector<SimulationResult>& results_;
  Figure figure_;
  Eigen::Index stride_ = 1;
  std::vector<Eigen::Index> rows_;
};

PlotSeries Series(const GainSetRun& g, int column, const std::string& suffix = "") {
  PlotSeries s;
  s.label = g.report->name + suffix;
  s.y_column = column;
  s.color = g.color;
  s.dash = g.dash;
  s.width = g.report->tuned ? 1.6 : 1.3;
  return s;
}

PlotSeries ReferenceSeries(int column) {
  PlotSeries s;
  s.label = "reference";
  s.y_column = column;
  s.color = "#000000";
  s.dash = 3;
  s.width = 2.0;
  return s;
}

std::string Labelled(const SignalInfo& s) {
  return s.unit.empty() || s.unit == "1" ? s.name : s.name + " (" + s.unit + ")";
}

const char* const kTime = "time (s)";

// The five figures of one scenario: outputs vs reference, errors, inputs, sliding variables,
// physical states.
std::vector<Figure> ScenarioFigures(const std::string& scenario, const std::string& plant_name,
                                    const Plant& plant, const std::vector<GainSetRun>& sets,
                                    const std::vector<SimulationResult>& results) {
  const auto& shape = plant.shape();
  const int n = plant.chain_order();
  const std::string where = plant_name + ", " + scenario + " (nominal member)";
  std::vector<Figure> figures;
  auto per_set = [&](TimeFigure& f, PlotPanel& panel, const std::string& column_stem,
                     const Eigen::MatrixXd Trajectory::*matrix, Eigen::Index column,
                     const std::string& legend_suffix = "") {
    for (std::size_t g = 0; g < sets.size(); ++g) {
      const int c = f.AddColumn(sets[g].report->name + "_" + column_stem, g, matrix, column);
      panel.series.push_back(Series(sets[g], c, legend_suffix));
    }
  };
  // One panel per signal, signal k being column k of a trajectory matrix.
  auto one_panel_each = [&](const std::string& name, const std::string& title,
                            const std::vector<SignalInfo>& signals,
                            const Eigen::MatrixXd Trajectory::*matrix) {
    TimeFigure f(scenario + "_" + name, title + " — " + where, results);
    for (std::size_t k = 0; k < signals.size(); ++k) {
      PlotPanel panel{kTime, Labelled(signals[k])};
      per_set(f, panel, ColumnName(signals[k]), matrix, static_cast<Eigen::Index>(k));
      f.AddPanel(std::move(panel));
    }
    figures.push_back(std::move(f.figure()));
  };
  {
    TimeFigure f(scenario + "_outputs", "Tracked outputs vs reference — " + where, results);
    for (std::size_t i = 0; i < shape.outputs.size(); ++i) {
      const auto& y = shape.outputs[i];
      PlotPanel panel{kTime, Labelled(y)};
      const auto column = static_cast<Eigen::Index>(i);
      panel.series.push_back(
          ReferenceSeries(f.AddColumn("reference_" + ColumnName(y), 0, &Trajectory::reference, column)));
      for (std::size_t g = 0; g < sets.size(); ++g) {
        // y = y_d + e (the measured output, whatever state it is computed from).
        const int c = f.AddSignal(sets[g].report->name + "_" + ColumnName(y), g,
                                  [&](const Trajectory& t, Eigen::Index k) {
                                    return t.reference(k, column) + t.errors(k, column * n);
                                  });
        panel.series.push_back(Series(sets[g], c));
      }
      f.AddPanel(std::move(panel));
    }
    figures.push_back(std::move(f.figure()));
  }
  {
    TimeFigure f(scenario + "_errors", "Tracking errors e = y - y_d and derivatives — " + where,
                 results);
    for (std::size_t i = 0; i < shape.outputs.size(); ++i) {
      for (int k = 0; k < n; ++k) {
        const SignalInfo e = ErrorSignal(shape.outputs[i], k);
        PlotPanel panel{kTime, Labelled(e)};
        per_set(f, panel, ColumnName(e), &Trajectory::errors, static_cast<Eigen::Index>(i) * n + k);
        f.AddPanel(std::move(panel));
      }
    }
    figures.push_back(std::move(f.figure()));
  }
  one_panel_each("inputs", "Applied (saturated) inputs", shape.inputs, &Trajectory::inputs);
  {
    TimeFigure f(scenario + "_sliding",
                 "Sliding variables (sigma of INTSMC, s of NTSMC; units in the legend) — " + where,
                 results);
    for (std::size_t i = 0; i < shape.outputs.size(); ++i) {
      PlotPanel panel{kTime, "sliding variable of " + shape.outputs[i].name};
      for (std::size_t g = 0; g < sets.size(); ++g) {
        const std::string unit =
            PerSecondUnit(shape.outputs[i].unit, sets[g].controller->sliding_time_exponent());
        const int c = f.AddColumn(
            sets[g].report->name + "_" + ColumnName({"sliding_" + shape.outputs[i].name, unit}), g,
            &Trajectory::sliding, static_cast<Eigen::Index>(i));
        panel.series.push_back(Series(sets[g], c, " (" + unit + ")"));
      }
      f.AddPanel(std::move(panel));
    }
    figures.push_back(std::move(f.figure()));
  }
  one_panel_each("states", "Physical states of the true plant", shape.states, &Trajectory::states);
  return figures;
}

// Best robust cost vs objective evaluations: the global stage's running best, then the local
// stage's per-iteration (frozen-weight) cost, for every tuned set; the published sets' costs as
// horizontal references.
Figure ConvergenceFigure(const TuneReport& tuned, const std::vector<GainSetRun>& sets) {
  Figure f;
  f.name = "convergence";
  f.title = "Tuning convergence — " + tuned.plant + " (global: NLopt running best; local: Ceres)";
  PlotPanel panel{"objective evaluations", "robust cost (0.5 = published INTSMC)"};
  long last = 1;
  for (const auto& g : tuned.gain_sets) {
    if (g.tuned) last = std::max(last, g.evaluations);
  }
  auto add = [&](const std::string& name, std::vector<double> x, std::vector<double> y) {
    const std::size_t rows = std::max(x.size(), f.columns.empty() ? 0 : f.columns.front().size());
    for (auto& c : f.columns) c.resize(rows, std::nan(""));
    x.resize(rows, std::nan(""));
    y.resize(rows, std::nan(""));
    f.column_names.push_back(name + "_evaluation");
    f.columns.push_back(std::move(x));
    f.column_names.push_back(name + "_cost");
    f.columns.push_back(std::move(y));
    return static_cast<int>(f.columns.size()) - 1;
  };
  for (const auto& s : sets) {
    const GainSetReport& g = *s.report;
    if (g.tuned) {
      std::vector<double> x, y;
      for (std::size_t k = 0; k < g.global.trace.best_cost.size(); ++k) {
        x.push_back(static_cast<double>(k + 1));
        y.push_back(g.global.trace.best_cost[k]);
      }
      PlotSeries global = Series(s, add(g.name + "_global", x, y), " global");
      global.x_column = global.y_column - 1;
      global.with = "steps";
      panel.series.push_back(global);
      if (g.local_run && !g.local.trace.empty()) {
        x.clear();
        y.clear();
        for (const auto& [evaluations, cost] : g.local.trace) {
          x.push_back(static_cast<double>(g.global.evaluations + evaluations));
          y.push_back(cost);
        }
        PlotSeries local = Series(s, add(g.name + "_local", x, y), " local");
        local.x_column = local.y_column - 1;
        local.with = "linespoints";
        local.dash = 1;
        panel.series.push_back(local);
      }
    } else {
      PlotSeries ref = Series(s, add(g.name, {1.0, static_cast<double>(last)},
                                     {g.evaluation.cost, g.evaluation.cost}));
      ref.x_column = ref.y_column - 1;
      panel.series.push_back(ref);
    }
  }
  f.panels.push_back(std::move(panel));
  return f;
}

// ---- Held-out evaluation ----------------------------------------------------------------------

struct HeldOutResult {
  std::vector<TuningScenario> members;
  std::vector<GainEvaluation> evaluations;  // per gain set
};

struct Summary {
  int cases = 0, failures = 0;
  double mean = NAN, p95 = NAN, worst = NAN;
};

Summary Summarise(const std::vector<double>& values) {
  Summary s;
  std::vector<double> finite;
  for (double v : values) {
    ++s.cases;
    if (std::isfinite(v)) {
      finite.push_back(v);
    } else {
      ++s.failures;
    }
  }
  if (finite.empty()) return s;
  double sum = 0;
  for (double v : finite) sum += v;
  s.mean = sum / static_cast<double>(finite.size());
  s.p95 = Quantile(finite, 0.95);
  s.worst = *std::max_element(finite.begin(), finite.end());
  return s;
}

std::vector<std::size_t> MembersOf(const std::vector<TuningScenario>& members,
                                   const std::string& scenario) {
  std::vector<std::size_t> index;
  for (std::size_t m = 0; m < members.size(); ++m) {
    if (members[m].scenario.name == scenario) index.push_back(m);
  }
  return index;
}

Figure HeldOutFigure(const TuneConfig& config, const HeldOutResult& h,
                     const std::vector<GainSetRun>& sets) {
  Figure f;
  f.name = "held_out";
  f.title = "Held-out cases: distribution of the score (RMSE / published INTSMC RMSE on the "
            "nominal member; failed runs omitted)";
  for (const auto& scenario : config.scenario_names) {
    const auto index = MembersOf(h.members, scenario);
    PlotPanel panel{"score J (1 = published INTSMC on the nominal " + scenario + " case)",
                    "fraction of " + scenario + " cases <= J"};
    std::vector<double> fraction;
    for (std::size_t k = 0; k < index.size(); ++k) {
      fraction.push_back(static_cast<double>(k + 1) / static_cast<double>(index.size()));
    }
    f.column_names.push_back(scenario + "_fraction");
    f.columns.push_back(fraction);
    const int fraction_column = static_cast<int>(f.columns.size()) - 1;
    for (std::size_t g = 0; g < sets.size(); ++g) {
      std::vector<double> sorted;
      for (auto m : index) sorted.push_back(h.evaluations[g].scenario_score[m]);
      std::sort(sorted.begin(), sorted.end(), [](double a, double b) {
        return std::isfinite(a) && (!std::isfinite(b) || a < b);  // failures (NaN) last
      });
      f.column_names.push_back(scenario + "_" + sets[g].report->name + "_score_sorted");
      f.columns.push_back(sorted);
      PlotSeries s = Series(sets[g], static_cast<int>(f.columns.size()) - 1);
      std::swap(s.x_column, s.y_column);
      s.y_column = fraction_column;
      s.with = "steps";
      panel.series.push_back(s);
    }
    f.panels.push_back(std::move(panel));
  }
  // Columns of different scenarios may differ in length.
  std::size_t rows = 0;
  for (const auto& c : f.columns) rows = std::max(rows, c.size());
  for (auto& c : f.columns) c.resize(rows, std::nan(""));
  return f;
}

std::string HeldOutCsv(const HeldOutResult& h, const std::vector<GainSetRun>& sets,
                       const TuneReport& tuned) {
  std::ostringstream out;
  std::vector<std::string> truth_keys, setting_keys;
  for (const auto& [k, v] : h.members.front().truth) truth_keys.push_back(k);
  std::set<std::string> settings;
  for (const auto& m : h.members) {
    for (const auto& [k, v] : m.settings) settings.insert(k);
  }
  setting_keys.assign(settings.begin(), settings.end());
  out << "case,scenario";
  for (const auto& k : truth_keys) out << "," << k;
  for (const auto& k : setting_keys) out << "," << k;
  for (const auto& g : sets) {
    out << "," << g.report->name << "_score";
    for (std::size_t c = 0; c < tuned.output_names.size(); ++c) {
      out << "," << g.report->name << "_rmse_" << ColumnName({"e_" + tuned.output_names[c],
                                                               tuned.output_units[c]});
    }
  }
  out << "\n";
  for (std::size_t m = 0; m < h.members.size(); ++m) {
    const auto& member = h.members[m];
    out << member.label << "," << member.scenario.name;
    for (const auto& k : truth_keys) out << "," << FormatNumber(member.truth.at(k));
    for (const auto& k : setting_keys) {
      auto it = member.settings.find(k);
      out << "," << (it != member.settings.end() ? FormatNumber(it->second) : "");
    }
    for (std::size_t g = 0; g < sets.size(); ++g) {
      out << "," << FormatNumber(h.evaluations[g].scenario_score[m]);
      for (double r : h.evaluations[g].rmse[m]) out << "," << FormatNumber(r);
    }
    out << "\n";
  }
  return out.str();
}

// "tuned_ntsmc is worse than published_ntsmc on 3 of 32 held-out cases (worst: ...)".
std::vector<std::string> WorseThanPublished(const HeldOutResult& h,
                                            const std::vector<GainSetRun>& sets) {
  std::vector<std::string> flags;
  for (std::size_t t = 0; t < sets.size(); ++t) {
    const GainSetReport& tuned_set = *sets[t].report;
    if (!tuned_set.tuned) continue;
    for (std::size_t p = 0; p < sets.size(); ++p) {
      const GainSetReport& published = *sets[p].report;
      if (published.tuned) continue;
      // Tuning set (scores of gains.json).
      int worse = 0;
      for (std::size_t s = 0; s < tuned_set.evaluation.scenario_score.size(); ++s) {
        const double a = tuned_set.evaluation.scenario_score[s];
        const double b = published.evaluation.scenario_score[s];
        if (!(a <= b) && !std::isnan(b)) ++worse;
      }
      if (worse > 0) {
        flags.push_back("**" + tuned_set.name + " is worse than " + published.name + " on " +
                        std::to_string(worse) + " of " +
                        std::to_string(tuned_set.evaluation.scenario_score.size()) +
                        " tuning-set members.**");
      }
      // Held-out set.
      worse = 0;
      double worst_ratio = 0;
      std::string worst_case;
      for (std::size_t m = 0; m < h.members.size(); ++m) {
        const double a = h.evaluations[t].scenario_score[m];
        const double b = h.evaluations[p].scenario_score[m];
        if (std::isnan(b)) continue;  // the published set failed here
        if (!(a <= b)) {
          ++worse;
          const double ratio = std::isnan(a) ? HUGE_VAL : a / b;
          if (ratio > worst_ratio) {
            worst_ratio = ratio;
            worst_case = h.members[m].label;
          }
        }
      }
      if (worse > 0) {
        flags.push_back("**" + tuned_set.name + " is worse than " + published.name + " on " +
                        std::to_string(worse) + " of " + std::to_string(h.members.size()) +
                        " held-out cases** (largest ratio " +
                        (std::isfinite(worst_ratio) ? Sig(worst_ratio, 3) : std::string("failed")) +
                        " on " + worst_case + ", see held_out.csv).");
      }
    }
  }
  return flags;
}

// ---- Markdown --------------------------------------------------------------------------------

std::string GainValues(const GainSetReport& g) {
  std::string s;
  for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
    s += (i ? ", " : "") + g.gain_names[i] + " = " +
         Sig(g.gains[static_cast<Eigen::Index>(i)], 5);
  }
  return s;
}

}  // namespace

double Quantile(std::vector<double> values, double q) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
               values.end());
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double h = (static_cast<double>(values.size()) - 1) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

std::string SensitivityInterpretation(const GainSetReport& g,
                                      const std::vector<SearchDimension>& space,
                                      bool max_type_aggregate) {
  const SensitivityResult& s = g.sensitivity;
  const auto n = static_cast<Eigen::Index>(g.gain_names.size());
  std::ostringstream text;
  // Gains held at a search bound (to a relative 1e-6), and whether the cost still falls
  // beyond it (the bound is active) or not.
  std::vector<std::string> active_bounds, inactive_bounds;
  for (Eigen::Index i = 0; i < n && static_cast<std::size_t>(i) < space.size(); ++i) {
    const auto& d = space[static_cast<std::size_t>(i)];
    const double v = g.gains[i];
    const double slope = s.log_sensitivity[i];
    const double tol = 1e-6 * std::max(std::abs(d.lower), std::abs(d.upper));
    const bool at_lower = std::abs(v - d.lower) <= tol, at_upper = std::abs(v - d.upper) <= tol;
    if (!at_lower && !at_upper) continue;
    const std::string item = d.name + " (" + (at_lower ? "lower" : "upper") + " bound " +
                             FormatNumber(at_lower ? d.lower : d.upper) + ", slope " +
                             Sig(slope, 2) + ")";
    const bool active = at_lower ? slope > kStationarySensitivity : slope < -kStationarySensitivity;
    (active ? active_bounds : inactive_bounds).push_back(item);
  }
  Eigen::Index top = 0;
  s.log_sensitivity.cwiseAbs().maxCoeff(&top);
  const double top_value = s.log_sensitivity[top];
  if (std::abs(top_value) < kStationarySensitivity) {
    text << "The cost is stationary in every gain (|d ln J / d ln g| < " << kStationarySensitivity
         << "), as at an interior optimum.";
  } else {
    text << "The cost is most sensitive to " << g.gain_names[static_cast<std::size_t>(top)]
         << " (d ln J / d ln g = " << Sig(top_value, 3) << ": 1 % more "
         << g.gain_names[static_cast<std::size_t>(top)] << " changes the cost by "
         << Sig(top_value, 2) << " %).";
  }
  const auto& scores = g.evaluation.scenario_score;
  if (max_type_aggregate && scores.size() > 1 && std::abs(top_value) >= kStationarySensitivity) {
    const double worst = *std::max_element(scores.begin(), scores.end());
    const auto close = std::count_if(scores.begin(), scores.end(),
                                     [&](double v) { return v >= (1 - kCostRise) * worst; });
    if (close > 1) {
      text << " " << close << " of " << scores.size()
           << " tuning members score within 1 % of the worst: the robust optimum balances them "
              "at a kink of the aggregate, where the slope with frozen weights need not vanish.";
    }
  }
  if (!active_bounds.empty()) {
    text << " Held by a search bound: " << JoinNames(active_bounds)
         << ": the cost still falls beyond it, so the bound, not the objective, stops the search "
            "(widen [bounds] if the admissible range allows).";
  }
  if (!inactive_bounds.empty()) {
    text << " At a search bound with no pull beyond it: " << JoinNames(inactive_bounds) << ".";
  }
  text << " The Jacobian of the residuals in ln g has condition number "
       << (std::isfinite(s.condition_number) ? Sig(s.condition_number, 3) : std::string("infinite"))
       << ".";
  if (s.poorly_determined.empty()) {
    text << " Every direction in gain space is well determined by the objective.";
  }
  for (int d : s.poorly_determined) {
    const Eigen::VectorXd v = s.directions.col(d);
    std::vector<std::pair<double, Eigen::Index>> parts;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (std::abs(v[i]) >= kCollinearComponent) parts.push_back({std::abs(v[i]), i});
    }
    std::sort(parts.rbegin(), parts.rend());
    const double sigma = s.singular_values[d];
    // Along a unit direction, J rises by about 0.5 sigma^2 t^2 (Gauss-Newton): the step t that
    // raises J by kCostRise relative is sqrt(2 kCostRise J) / sigma.
    const double step = sigma > 0 ? std::sqrt(2 * kCostRise * s.cost) / sigma : HUGE_VAL;
    std::string combo;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      const Eigen::Index i = parts[k].second;
      combo += (k ? (v[i] >= 0 ? " + " : " - ") : (v[i] >= 0 ? "" : "-")) +
               FormatFixed(std::abs(v[i]), 2) + " ln " + g.gain_names[static_cast<std::size_t>(i)];
    }
    text << " Poorly determined (singular value " << Sig(sigma, 2) << ", "
         << Sig(sigma / s.singular_values[0], 2) << " of the largest): ";
    if (parts.size() >= 2) {
      std::vector<std::string> names;
      for (const auto& p : parts) names.push_back(g.gain_names[static_cast<std::size_t>(p.second)]);
      std::string joined;
      for (std::size_t k = 0; k < names.size(); ++k) {
        joined += (k == 0 ? "" : k + 1 == names.size() ? " and " : ", ") + names[k];
      }
      text << joined << " are nearly collinear: along " << combo;
    } else if (parts.size() == 1) {
      text << g.gain_names[static_cast<std::size_t>(parts.front().second)]
           << " is barely determined: along " << combo;
    } else {
      text << "a direction spread over all gains";
    }
    text << " the gains can change by a factor of "
         << (std::isfinite(step) && step < 50 ? Sig(std::exp(step), 3) : std::string("> 1e20"))
         << " while the cost rises by only 1 %.";
  }
  return text.str();
}

int RunReportCommand(const TuneConfig& config, const TuneReport& tuned, const std::string& dir,
                     bool quiet, std::ostream& out, std::ostream& err) {
  const std::vector<GainSetRun> sets = RebuildGainSets(config, tuned);
  const std::string gnuplot = FindGnuplot();
  const int threads = std::max(1, config.objective.threads);
  const auto tuning = BuildTuningSet(config);

  // Nominal member of each tuned scenario: every gain set simulated and kept.
  struct ScenarioRuns {
    const TuningScenario* member = nullptr;
    std::vector<SimulationResult> results;
    std::vector<TrackingMetrics> metrics;
  };
  std::vector<ScenarioRuns> nominal;
  for (const auto& name : config.scenario_names) {
    ScenarioRuns r;
    for (const auto& m : tuning) {
      if (m.scenario.name == name) {
        r.member = &m;
        break;
      }
    }
    r.results.resize(sets.size());
    r.metrics.resize(sets.size());
    nominal.push_back(std::move(r));
  }
  ParallelFor(static_cast<int>(nominal.size() * sets.size()), threads, [&](int job) {
    auto& r = nominal[static_cast<std::size_t>(job) / sets.size()];
    const auto g = static_cast<std::size_t>(job) % sets.size();
    const auto& m = *r.member;
    r.results[g] = Simulate(*m.plants.truth, *m.plants.nominal, *sets[g].controller,
                            sets[g].report->gains, m.scenario, config.simulation);
    r.metrics[g] = ComputeMetrics(r.results[g].trajectory, *m.plants.truth, m.window);
  });

  // Held-out set, normalised by the published INTSMC RMSE of each scenario's nominal member.
  std::map<std::string, std::vector<double>> normalisation;
  for (std::size_t s = 0; s < tuned.scenario_names.size(); ++s) {
    normalisation.emplace(tuned.scenario_names[s], tuned.normalisation[s]);  // first one wins
  }
  HeldOutResult held_out;
  held_out.members = BuildHeldOutSet(config, normalisation);
  const int inputs = held_out.members.front().plants.truth->num_inputs();
  const std::vector<double> none(static_cast<std::size_t>(inputs), std::nan(""));
  for (const auto& g : sets) {
    RobustObjective objective(*g.controller, held_out.members, SearchSpace(*g.controller, config),
                              {none, none, none, none}, config.simulation, config.objective);
    held_out.evaluations.push_back(objective.Evaluate(g.report->gains));
  }

  // Figures.
  std::vector<Figure> figures;
  for (const auto& r : nominal) {
    for (auto& f : ScenarioFigures(r.member->scenario.name, tuned.plant, *r.member->plants.truth,
                                   sets, r.results)) {
      figures.push_back(std::move(f));
    }
  }
  figures.push_back(ConvergenceFigure(tuned, sets));
  figures.push_back(HeldOutFigure(config, held_out, sets));
  std::vector<RenderResult> rendered;
  for (const auto& f : figures) rendered.push_back(RenderFigure(dir + "/figures", f, gnuplot));

  // ---- report.md ----
  std::ostringstream md;
  const PlantEntry& plant = *config.plant;
  md << "# smctune report — " << tuned.plant << "\n\n";
  md << plant.summary << ". Tuned by `smctune tune` ("
     << (tuned.config_source.empty() ? config.source : tuned.config_source) << ", seed " << tuned.seed
     << (tuned.interrupted ? ", **interrupted: best gains so far**" : "") << "); this report by "
     << "`smctune report " << dir << "`. All quantities SI.\n\n";

  // Summary.
  md << "## Summary\n\n";
  std::vector<const GainSetRun*> tuned_sets;
  for (const auto& g : sets) {
    if (g.report->tuned) tuned_sets.push_back(&g);
  }
  std::sort(tuned_sets.begin(), tuned_sets.end(), [](const GainSetRun* a, const GainSetRun* b) {
    return a->report->evaluation.cost < b->report->evaluation.cost;
  });
  const auto held_out_scores = [&](std::size_t g) { return Summarise(held_out.evaluations[g].scenario_score); };
  if (!tuned_sets.empty()) {
    const GainSetReport& best = *tuned_sets.front()->report;
    md << "- **Winner: " << best.name << "** with robust objective " << Sig(best.evaluation.cost)
       << " (0.5 = the published INTSMC gains on this scenario set; lower is better)";
    if (tuned_sets.size() > 1) {
      const GainSetReport& second = *tuned_sets[1]->report;
      md << ", " << Percent(1 - best.evaluation.cost / second.evaluation.cost) << " below "
         << second.name << " (" << Sig(second.evaluation.cost) << ")";
    }
    md << ".";
    for (const auto& g : sets) {
      if (!g.report->tuned) md << " " << g.report->name << ": " << Sig(g.report->evaluation.cost) << ".";
    }
    md << "\n";
    md << "- **Held out** (" << held_out.members.size() << " cases never seen by the tuner; score "
       << "= RMSE relative to the published INTSMC on the nominal case, mean / 95th percentile / "
          "worst):";
    for (std::size_t g = 0; g < sets.size(); ++g) {
      const Summary h = held_out_scores(g);
      md << (g ? ";" : "") << " " << sets[g].report->name << " " << Sig(h.mean, 3) << " / "
         << Sig(h.p95, 3) << " / " << Sig(h.worst, 3)
         << (h.failures ? " (" + std::to_string(h.failures) + " failed)" : "");
    }
    md << ".\n";
    md << "- **Effort** of " << best.name << " on the nominal member:";
    for (std::size_t j = 0; j < tuned.input_names.size() && j < best.evaluation.nominal_effort.size(); ++j) {
      const auto& e = best.evaluation.nominal_effort[j];
      md << (j ? ";" : "") << " max |" << tuned.input_names[j] << "| = " << Sig(e.max_abs) << " "
         << tuned.input_units[j] << " (limit " << Sig(tuned.limits.max_abs[j]) << "), RMS "
         << Sig(e.rms) << " (limit " << Sig(tuned.limits.rms[j]) << "), TV "
         << Sig(e.total_variation_per_s) << " " << tuned.input_units[j] << "/s (limit "
         << Sig(tuned.limits.total_variation_per_s[j]) << ")";
    }
    md << ". The limits are the published INTSMC gains' own effort unless the config says "
          "otherwise; the objective's penalty term is " << Sig(best.evaluation.penalty, 3) << ".\n";
  }
  const auto flags = WorseThanPublished(held_out, sets);
  if (flags.empty()) {
    md << "- No tuned set is worse than any published gain set on any tuning or "
          "held-out case.\n";
  }
  for (const auto& f : flags) md << "- " << f << "\n";
  for (const auto& r : nominal) {
    for (std::size_t g = 0; g < sets.size(); ++g) {
      if (!r.results[g].ok()) {
        md << "- **" << sets[g].report->name << " fails on the nominal " << r.member->scenario.name
           << " case: " << r.results[g].message << "**\n";
      }
    }
  }

  // Gains.
  md << "\n## Gain sets\n\n| gain set | controller | gains | robust objective |\n|---|---|---|---|\n";
  for (const auto& g : sets) {
    md << "| " << g.report->name << " | " << g.report->controller << " | " << GainValues(*g.report)
       << " | " << Sig(g.report->evaluation.cost) << " |\n";
  }

  // Nominal scenarios: RMSE per state and effort.
  for (const auto& r : nominal) {
    const Plant& p = *r.member->plants.truth;
    md << "\n## Nominal " << r.member->scenario.name << " case (" << r.member->label << ", "
       << Sig(r.member->window.start_s) << "–" << Sig(r.member->window.end_s) << " s)\n\n";
    md << "RMSE of each error state:\n\n| gain set |";
    const int columns = p.num_channels() * p.chain_order();
    for (int c = 0; c < columns; ++c) md << " " << Labelled(ErrorSignalOfColumn(p, c)) << " |";
    md << "\n|---|";
    for (int c = 0; c < columns; ++c) md << "---|";
    md << "\n";
    for (std::size_t g = 0; g < sets.size(); ++g) {
      md << "| " << sets[g].report->name << " |";
      for (int c = 0; c < columns; ++c) {
        md << " " << (r.results[g].ok() ? Sig(r.metrics[g].error_rmse[static_cast<std::size_t>(c)]) : "failed") << " |";
      }
      md << "\n";
    }
    md << "\nEffort (chattering = total variation of the input per second):\n\n"
       << "| gain set | input | max \\|u\\| | RMS u | TV/s | saturated |\n|---|---|---|---|---|---|\n";
    for (std::size_t g = 0; g < sets.size(); ++g) {
      for (int j = 0; j < p.num_inputs(); ++j) {
        const auto& in = p.shape().inputs[static_cast<std::size_t>(j)];
        const auto& e = r.metrics[g].effort[static_cast<std::size_t>(j)];
        md << "| " << sets[g].report->name << " | " << in.name << " (" << in.unit << ") | "
           << Sig(e.max_abs) << " | " << Sig(e.rms) << " | " << Sig(e.total_variation_per_s)
           << " | " << Percent(e.saturated_fraction) << " |\n";
      }
    }
  }

  // Tuning set scores.
  md << "\n## Tuning scenario set\n\nScore J_s = RMSE / published INTSMC RMSE on the same member "
        "(RMS over channels); the robust objective aggregates them ("
     << ToString(config.objective.aggregation) << ").\n\n| member |";
  for (const auto& g : sets) md << " " << g.report->name << " |";
  md << "\n|---|";
  for (std::size_t g = 0; g < sets.size(); ++g) md << "---|";
  md << "\n";
  for (std::size_t s = 0; s < tuned.scenario_labels.size(); ++s) {
    md << "| " << tuned.scenario_labels[s] << " |";
    for (const auto& g : sets) {
      const auto& scores = g.report->evaluation.scenario_score;
      md << " " << (s < scores.size() ? Sig(scores[s], 4) : "failed") << " |";
    }
    md << "\n";
  }

  // Held-out.
  md << "\n## Held-out evaluation\n\n";
  md << held_out.members.size() << " cases (" << config.held_out.members << " per scenario, Latin "
     << "hypercube, seed " << config.held_out.seed << "), disjoint from the tuning set (checked "
     << "case by case). Ranges sampled:";
  for (const auto& [name, range] : config.held_out.truth) {
    if (range.first < range.second) md << " " << name << " ∈ [" << Sig(range.first) << ", " << Sig(range.second) << "];";
  }
  for (const auto& scenario : config.scenario_names) {
    for (const auto& [name, range] : config.held_out.settings.at(scenario)) {
      if (range.first < range.second) {
        md << " " << scenario << "." << name << " ∈ [" << Sig(range.first) << ", " << Sig(range.second) << "];";
      }
    }
  }
  md << " everything else at the scenario's values. Score = RMS over channels of RMSE / published "
        "INTSMC RMSE on the nominal member of the same scenario (so published INTSMC scores 1 on "
        "that member). Every case and gain set: `held_out.csv`.\n";
  for (const auto& scenario : config.scenario_names) {
    const auto index = MembersOf(held_out.members, scenario);
    md << "\n### " << scenario << " (" << index.size() << " cases)\n\n| gain set | failed | score mean | p95 | worst |";
    for (std::size_t c = 0; c < tuned.output_names.size(); ++c) {
      md << " RMSE e_" << tuned.output_names[c] << " (" << tuned.output_units[c] << ") mean | p95 | worst |";
    }
    md << "\n|---|---|---|---|---|";
    for (std::size_t c = 0; c < tuned.output_names.size(); ++c) md << "---|---|---|";
    md << "\n";
    for (std::size_t g = 0; g < sets.size(); ++g) {
      std::vector<double> scores;
      std::vector<std::vector<double>> rmse(tuned.output_names.size());
      for (auto m : index) {
        scores.push_back(held_out.evaluations[g].scenario_score[m]);
        for (std::size_t c = 0; c < rmse.size(); ++c) rmse[c].push_back(held_out.evaluations[g].rmse[m][c]);
      }
      const Summary h = Summarise(scores);
      md << "| " << sets[g].report->name << " | " << h.failures << " | " << Sig(h.mean) << " | "
         << Sig(h.p95) << " | " << Sig(h.worst) << " |";
      for (const auto& values : rmse) {
        const Summary r = Summarise(values);
        md << " " << Sig(r.mean) << " | " << Sig(r.p95) << " | " << Sig(r.worst) << " |";
      }
      md << "\n";
    }
  }

  // Sensitivity.
  md << "\n## Sensitivity at the optimum\n\nFrom the Jacobian of the residuals that the Ceres "
        "stage uses (central differences, local-stage tolerances), with the aggregate's weights "
        "frozen at the optimum. d ln J / d ln g: relative change of the robust cost per relative "
        "change of a gain (≈ 0 at an interior optimum). Singular values of dr/d ln g: how well "
        "each combination of ln g is determined.\n";
  for (const auto& g : sets) {
    const GainSetReport& r = *g.report;
    if (!r.tuned) continue;
    md << "\n### " << r.name << "\n\n";
    if (!r.sensitivity_run) {
      md << "Not computed (the run was interrupted or the residuals could not be evaluated).\n";
      continue;
    }
    const auto space = SearchSpace(*g.controller, config);
    md << "| gain | value | unit | search range | d ln J / d ln g |\n|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < r.gain_names.size(); ++i) {
      md << "| " << r.gain_names[i] << " | " << Sig(r.gains[static_cast<Eigen::Index>(i)], 5) << " | "
         << r.gain_units[i] << " | [" << FormatNumber(space[i].lower) << ", " << FormatNumber(space[i].upper)
         << "] | " << Sig(r.sensitivity.log_sensitivity[static_cast<Eigen::Index>(i)], 3) << " |\n";
    }
    md << "\nSingular values:";
    for (Eigen::Index k = 0; k < r.sensitivity.singular_values.size(); ++k) {
      md << (k ? "," : "") << " " << Sig(r.sensitivity.singular_values[k], 3);
    }
    md << "; condition number "
       << (std::isfinite(r.sensitivity.condition_number) ? Sig(r.sensitivity.condition_number, 3)
                                                        : std::string("infinite"))
       << ".\n\n"
       << SensitivityInterpretation(r, space, config.objective.aggregation != Aggregation::kMean)
       << "\n";
  }

  // Convergence.
  md << "\n## Convergence\n\n| gain set | global evaluations | global best | NLopt status | "
        "local iterations | local evaluations | local start → final | accepted | wall time (s) |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& g : sets) {
    const GainSetReport& r = *g.report;
    if (!r.tuned) continue;
    md << "| " << r.name << " | " << r.global.evaluations << " | " << Sig(r.global.cost, 5) << " | "
       << r.global.status << " | ";
    if (r.local_run) {
      md << r.local.iterations << " | " << r.local.evaluations << " | " << Sig(r.local.start_cost, 5)
         << " → " << Sig(r.local.final_cost, 5) << " | " << (r.local.accepted ? "yes" : "no") << " | ";
    } else {
      md << "— | — | — | — | ";
    }
    md << Sig(r.wall_time_s, 3) << " |\n";
  }

  // Figures.
  md << "\n## Figures\n\nEach figure has its data beside it (`figures/NAME.csv`, decimated to at "
        "most " << kMaxFigurePoints << " points per series) and its gnuplot script "
        "(`figures/NAME.gp`). Published gains dashed, tuned gains solid; INTSMC blue, NTSMC red.\n";
  std::vector<std::string> skipped;
  for (std::size_t k = 0; k < figures.size(); ++k) {
    const Figure& f = figures[k];
    auto paper = plant.paper_figures.find(f.name);
    md << "\n### " << f.title << (paper != plant.paper_figures.end() ? " (" + paper->second + ")" : "")
       << "\n\n";
    if (rendered[k].rendered) {
      md << "![" << f.name << "](figures/" << f.name << ".png)\n\n";
    } else {
      md << "*Figure skipped: " << rendered[k].message << ".*\n\n";
      skipped.push_back(f.name);
    }
    md << "Data: [figures/" << f.name << ".csv](figures/" << f.name << ".csv)\n";
  }
  if (!skipped.empty()) {
    md << "\n**" << skipped.size() << " figures were skipped (" << JoinNames(skipped) << ")**: "
       << (gnuplot.empty() ? "gnuplot was not found. Install it with `sudo apt-get install "
                             "gnuplot-nox` (or run the README's set-up command), then re-run "
                             "`smctune report " + dir + "`."
                           : "gnuplot failed; see the messages above.")
       << "\n";
  }

  WriteFileAtomically(dir + "/held_out.csv", HeldOutCsv(held_out, sets, tuned));
  WriteFileAtomically(dir + "/report.md", md.str());
  if (!skipped.empty()) {
    err << "smctune report: " << skipped.size() << " figures skipped: "
        << (gnuplot.empty() ? "gnuplot not found (apt-get install gnuplot-nox)" : "gnuplot failed")
        << "\n";
  }
  if (!quiet) {
    out << "wrote " << dir << "/report.md, " << dir << "/held_out.csv and " << figures.size()
        << " figures in " << dir << "/figures (" << figures.size() - skipped.size()
        << " rendered)\n";
  }
  for (const auto& r : nominal) {
    for (const auto& result : r.results) {
      if (!result.ok()) return 1;
    }
  }
  return 0;
}

}  // namespace smctune
