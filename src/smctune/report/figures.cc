#include "smctune/report/figures.h"

#include <algorithm>
#include <cmath>

#include "smctune/report/trajectory_csv.h"

namespace smctune {
namespace {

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

PlotSeries Series(const ReportGainSet& g, int column, const std::string& suffix = "") {
  PlotSeries s;
  s.label = g.result->name + suffix;
  s.y_column = column;
  s.color = g.color;
  s.dash = g.dash;
  s.width = g.result->tuned ? 1.6 : 1.3;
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


const char* const kTime = "time (s)";

}  // namespace

std::string Labelled(const SignalInfo& s) {
  return s.unit.empty() || s.unit == "1" ? s.name : s.name + " (" + s.unit + ")";
}

std::vector<Figure> ScenarioFigures(const std::string& plant_name, const NominalRuns& runs,
                                    const std::vector<ReportGainSet>& sets) {
  const std::string& scenario = runs.member->scenario.name;
  const Plant& plant = *runs.member->plants.truth;
  const std::vector<SimulationResult>& results = runs.results;
  const auto& shape = plant.shape();
  const int n = plant.chain_order();
  const std::string where = plant_name + ", " + scenario + " (nominal member)";
  std::vector<Figure> figures;
  auto per_set = [&](TimeFigure& f, PlotPanel& panel, const std::string& column_stem,
                     const Eigen::MatrixXd Trajectory::*matrix, Eigen::Index column,
                     const std::string& legend_suffix = "") {
    for (std::size_t g = 0; g < sets.size(); ++g) {
      const int c = f.AddColumn(sets[g].result->name + "_" + column_stem, g, matrix, column);
      panel.series.push_back(Series(sets[g], c, legend_suffix));
    }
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
        const int c = f.AddSignal(sets[g].result->name + "_" + ColumnName(y), g,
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
  {
    // Each input twice: the whole run, and after the initial transient (the first 5 % of the
    // horizon), whose y range then fits the rest of the run instead of the transient's peak.
    TimeFigure f(scenario + "_inputs", "Applied (saturated) inputs — " + where, results);
    const double horizon = runs.member->scenario.horizon_s;
    for (std::size_t k = 0; k < shape.inputs.size(); ++k) {
      PlotPanel panel{kTime, Labelled(shape.inputs[k])};
      per_set(f, panel, ColumnName(shape.inputs[k]), &Trajectory::inputs, static_cast<Eigen::Index>(k));
      PlotPanel zoom = panel;
      zoom.y_label += " from " + FormatNumber(0.05 * horizon) + " s";
      zoom.x_min = 0.05 * horizon;
      zoom.x_max = horizon;
      f.AddPanel(std::move(panel));
      f.AddPanel(std::move(zoom));
    }
    figures.push_back(std::move(f.figure()));
  }
  {
    TimeFigure f(scenario + "_sliding",
                 "Sliding variables (sigma of INTSMC, s of NTSMC) — " + where,
                 results);
    for (std::size_t i = 0; i < shape.outputs.size(); ++i) {
      PlotPanel panel{kTime, "sliding variable of " + shape.outputs[i].name};
      for (std::size_t g = 0; g < sets.size(); ++g) {
        const std::string unit =
            PerSecondUnit(shape.outputs[i].unit, sets[g].controller->sliding_time_exponent());
        const int c = f.AddColumn(
            sets[g].result->name + "_" + ColumnName({"sliding_" + shape.outputs[i].name, unit}), g,
            &Trajectory::sliding, static_cast<Eigen::Index>(i));
        panel.series.push_back(Series(sets[g], c, " (" + unit + ")"));
      }
      f.AddPanel(std::move(panel));
    }
    figures.push_back(std::move(f.figure()));
  }
  {
    // Pressures in MPa (conventional; the CSV column names say so), everything else in SI.
    TimeFigure f(scenario + "_states", "Physical states of the true plant — " + where, results);
    for (std::size_t k = 0; k < shape.states.size(); ++k) {
      SignalInfo signal = shape.states[k];
      const bool pascal = signal.unit == "Pa";
      if (pascal) signal.unit = "MPa";
      PlotPanel panel{kTime, Labelled(signal)};
      const auto column = static_cast<Eigen::Index>(k);
      for (std::size_t g = 0; g < sets.size(); ++g) {
        const double scale = pascal ? 1e-6 : 1.0;
        const int c = f.AddSignal(sets[g].result->name + "_" + ColumnName(signal), g,
                                  [column, scale](const Trajectory& t, Eigen::Index i) {
                                    return scale * t.states(i, column);
                                  });
        panel.series.push_back(Series(sets[g], c));
      }
      f.AddPanel(std::move(panel));
    }
    figures.push_back(std::move(f.figure()));
  }
  return figures;
}

namespace {

// Appends an (x, y) column pair of its own length to a figure of columns of unequal length (all
// padded with NaN, no point); returns the y column.
int AddXY(Figure& f, const std::string& x_name, std::vector<double> x, const std::string& y_name,
          std::vector<double> y) {
  const std::size_t rows = std::max(x.size(), f.columns.empty() ? 0 : f.columns.front().size());
  for (auto& c : f.columns) c.resize(rows, std::nan(""));
  x.resize(rows, std::nan(""));
  y.resize(rows, std::nan(""));
  f.column_names.push_back(x_name);
  f.columns.push_back(std::move(x));
  f.column_names.push_back(y_name);
  f.columns.push_back(std::move(y));
  return static_cast<int>(f.columns.size()) - 1;
}

}  // namespace

Figure ConvergenceFigure(const TuningResult& tuned, const std::vector<ReportGainSet>& sets) {
  Figure f;
  f.name = "convergence";
  f.title = "Tuning convergence — " + tuned.plant + " (global: NLopt running best; local: Ceres)";
  // Log scale: the global stage starts at failure penalties (1e4) and ends near 0.5.
  PlotPanel panel{"objective evaluations", "robust cost (0.5 = published INTSMC; log scale)"};
  panel.log_y = true;
  long last = 1;
  for (const auto& g : tuned.gain_sets) {
    if (g.tuned) last = std::max(last, g.evaluations);
  }
  auto add = [&](const std::string& name, std::vector<double> x, std::vector<double> y) {
    return AddXY(f, name + "_evaluation", std::move(x), name + "_cost", std::move(y));
  };
  for (const auto& s : sets) {
    const GainSetResult& g = *s.result;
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

Figure ParetoFigure(const TuningResult& tuned, const std::vector<ReportGainSet>& sets) {
  const ParetoFront& front = tuned.pareto;
  Figure f;
  f.name = "pareto";
  f.title = "Accuracy against effort — " + tuned.plant + " (" + std::string(ToString(front.measure)) +
            " of u relative to " + front.reference + ")";
  PlotPanel panel{std::string(ToString(front.measure)) + " of u, worst member and input / reference",
                  "worst-case score J (1 = published INTSMC)"};
  auto add = [&](const std::string& name, std::vector<double> x, std::vector<double> y) {
    return AddXY(f, name + "_effort", std::move(x), name + "_worst_score", std::move(y));
  };
  for (const auto& s : sets) {
    const GainSetResult& g = *s.result;
    std::vector<std::pair<double, double>> line;  // the front: tuned set and sweep, within limits
    for (const auto& p : front.points) {
      if (p.controller != g.controller) continue;
      if (p.gain_set == g.name) {
        PlotSeries point = Series(s, add(g.name, {p.effort}, {p.worst_score}));
        point.x_column = point.y_column - 1;
        point.with = "points";
        point.point_type = g.tuned ? 5 : 4;  // tuned: filled square; published: open square
        point.point_size = 1.8;
        panel.series.push_back(point);
      }
      const bool published = p.gain_set.rfind("published_", 0) == 0;
      if (g.tuned && !published && p.ok && p.within_limit && !p.dominated) {
        line.emplace_back(p.effort, p.worst_score);
      }
    }
    if (!g.tuned || line.empty()) continue;
    std::sort(line.begin(), line.end());
    std::vector<double> x, y;
    for (const auto& [effort, score] : line) {
      x.push_back(effort);
      y.push_back(score);
    }
    PlotSeries series = Series(s, add(g.controller + "_front", x, y), " front");
    series.x_column = series.y_column - 1;
    series.label = g.controller + " front";  // its non-dominated points within their limits
    series.with = "linespoints";
    panel.series.push_back(series);
  }
  f.panels.push_back(std::move(panel));
  return f;
}

Figure HeldOutFigure(const std::vector<std::string>& scenario_names, const HeldOutResult& h,
                     const std::vector<ReportGainSet>& sets) {
  Figure f;
  f.name = "held_out";
  f.title = "Held-out cases: distribution of the score (failed runs omitted)";
  for (const auto& scenario : scenario_names) {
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
      f.column_names.push_back(scenario + "_" + sets[g].result->name + "_score_sorted");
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

}  // namespace smctune
