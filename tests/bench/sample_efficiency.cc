// Sample efficiency (issue 11, target 4): evaluations of the robust objective until the best
// cost comes within 1 % of the best value known, for smctune's default pipeline (NLopt, then
// Ceres: `Tune` with the tune config's options) against what a user would otherwise pick: CMA-ES
// and PSO (pagmo, a benchmark-only dependency) and the NLopt global search alone, per
// controller and seed, on a tune config's objective (its tolerances, its scenario set).
//
//   smctune_sample_efficiency [PLANT]... [--controller NAME]... [--search NAME]... [--seeds N]
//                             [--budget B]
//
// PLANT: robot_2dof, hydraulic_axis (default both). Every search stops at the target or at B
// evaluations (default 3000). --search smctune | nlopt | cmaes | pso runs only those searches
// (default all four): a search that needs a larger budget to be judged can get it alone. The best value known is the seed study's
// (results/PLANT/seed_study.json: the lowest cost the accuracy guard confirmed); without one,
// the lowest final cost of this study's runs, and the table says so.
//
// The alternatives get what a careful user would give them: the box of the search in the unit
// cube (CMA-ES's sigma0 = 0.3 of every range; the search space's log coordinates), the
// published gains as one member of the first population (smctune starts there too), pagmo's
// default parameters otherwise (CMA-ES: population 4 + 3 ln n, restarted with a new
// population when it converges; PSO: population 20, pagmo's variant 5).

#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "smctune/config/tune_config.h"
#include "smctune/core/config_error.h"
#include "smctune/core/violations.h"  // FormatNumber
#include "smctune/optim/global_search.h"
#include "smctune/report/json_io.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/search_space.h"
#include "smctune/tuning/tune.h"
#include "evaluations_to_target.h"  // this folder

namespace smctune {
namespace {

// One search's record: the best cost after every evaluation. It stops the search within 1 % of
// a known target (NaN: none, run the whole budget) or at the budget.
struct Trace {
  Trace(double target_cost, long max_evaluations) : target(target_cost), budget(max_evaluations) {}
  void Record(long evaluations, double best_so_far) {
    best.resize(static_cast<std::size_t>(evaluations), best_so_far);
    if (best_so_far <= 1.01 * target || evaluations >= budget) stop = true;
  }
  double target;
  long budget;
  std::vector<double> best;  // best[k]: the best cost after k + 1 evaluations
  Gains best_gains;          // where the search's best cost is (empty: unknown)
  std::atomic<bool> stop{false};
};

struct StopSearch {};  // thrown from a fitness call: ends a pagmo evolve at the target or budget

// The robust objective on the unit cube (x = lower + u (upper - lower) in search coordinates).
struct UnitCubeProblem {
  RobustObjective* objective = nullptr;
  Trace* trace = nullptr;
  pagmo::vector_double fitness(const pagmo::vector_double& u) const {
    if (trace->stop) throw StopSearch{};
    const Eigen::VectorXd x = FromUnit(u);
    const double cost = objective->Cost(x);
    if (trace->best.empty() || cost < trace->best.back()) trace->best_gains = objective->Decode(x);
    trace->Record(objective->evaluations(), std::min(cost, trace->best.empty() ? cost : trace->best.back()));
    return {cost};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    const auto n = static_cast<std::size_t>(objective->num_parameters());
    return {pagmo::vector_double(n, 0.0), pagmo::vector_double(n, 1.0)};
  }
  Eigen::VectorXd FromUnit(const pagmo::vector_double& u) const {
    const Eigen::VectorXd lo = objective->lower_bounds(), hi = objective->upper_bounds();
    Eigen::VectorXd x(lo.size());
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      x[i] = lo[i] + std::clamp(u[static_cast<std::size_t>(i)], 0.0, 1.0) * (hi[i] - lo[i]);
    }
    return x;
  }
  pagmo::vector_double ToUnit(const Eigen::VectorXd& x) const {
    const Eigen::VectorXd lo = objective->lower_bounds(), hi = objective->upper_bounds();
    pagmo::vector_double u(static_cast<std::size_t>(x.size()));
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      u[static_cast<std::size_t>(i)] = std::clamp((x[i] - lo[i]) / (hi[i] - lo[i]), 0.0, 1.0);
    }
    return u;
  }
};

// Runs `algorithm` (re-started with a new population when it ends early) until the trace stops.
template <typename Algorithm>
void RunPagmo(RobustObjective* objective, Trace* trace, const Eigen::VectorXd& start,
              unsigned population_size, unsigned seed, Algorithm make_algorithm) {
  UnitCubeProblem udp{objective, trace};
  const pagmo::problem problem(udp);
  for (unsigned restart = 0; !trace->stop; ++restart) {
    try {
      pagmo::population pop(problem, 0u, seed + 1000u * restart);
      pop.push_back(udp.ToUnit(start));  // the published gains, as smctune starts there
      for (unsigned k = 1; k < population_size; ++k) {
        pop.push_back(pop.random_decision_vector());
      }
      make_algorithm(seed + 1000u * restart).evolve(pop);
    } catch (const StopSearch&) {
      return;
    }
  }
}

struct Row {
  std::string controller, method;
  std::vector<std::vector<double>> traces;  // per seed
  std::vector<double> tight;  // the best point's cost at 100x tighter tolerances, per seed
};

// The median of the evaluations to target, "not reached" ones counting as infinite.
std::string Median(std::vector<long> v, long* value) {
  for (long& x : v) x = x < 0 ? std::numeric_limits<long>::max() : x;
  std::sort(v.begin(), v.end());
  *value = v[v.size() / 2];
  return *value == std::numeric_limits<long>::max() ? "not reached" : std::to_string(*value);
}

void Study(const std::string& plant, const std::vector<std::string>& only,
           const std::vector<std::string>& searches, int seeds, long budget) {
  const auto runs = [&](const char* search) {
    return searches.empty() || std::find(searches.begin(), searches.end(), search) != searches.end();
  };
  const std::string source = std::string(SMCTUNE_SOURCE_DIR) + "/configs/" + plant + ".tune.ini";
  const TuneConfig config = LoadTuneConfig(source, {});
  // The best value known per tuned set.
  std::map<std::string, double> best_known;
  const std::string study_file = std::string(SMCTUNE_SOURCE_DIR) + "/results/" + plant + "/seed_study.json";
  std::string best_source;
  if (std::filesystem::exists(study_file)) {
    std::ifstream in(study_file);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const StoredSeedStudy stored = ParseSeedStudy(text, study_file);
    for (const auto& set : stored.study.sets) best_known[set.name] = set.best();
    best_source = "results/" + plant + "/seed_study.json";
  }
  TuningProblem problem = config.problem;
  if (problem.simulation.method == IntegrationMethod::kAuto) {
    problem.simulation.method = ChooseTuningMethod(problem).method;
  }
  for (const auto& name : only) {
    const auto& tuned = problem.controllers;
    if (std::find(tuned.begin(), tuned.end(), name) == tuned.end()) {
      std::string names;
      for (const auto& c : tuned) names += (names.empty() ? "" : " ") + c;
      throw ConfigError("--controller = " + name + " violates: one of " + source +
                        "'s tune.controllers (" + names + ")");
    }
  }
  const ScenarioSet set = BuildNormalisedScenarioSet(problem, config.options.threads);
  RobustObjectiveOptions objective_options = problem.objective;
  objective_options.threads = config.options.threads;
  std::printf("| plant | controller | search | evaluations to target, seeds 1..%d | median | "
              "best cost at stop, per seed | its cost at 100x tighter tolerances |\n"
              "|---|---|---|---|---|---|---|\n", seeds);
  for (const auto& name : problem.controllers) {
    if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
    const std::string set_name = "tuned_" + name;
    const double known = best_known.count(set_name) ? best_known[set_name] : std::nan("");
    const auto controller = MakeTuningController(problem, name);
    const Gains published = PresetGains(*problem.plant, *controller);
    // The controller's global stage as Tune runs it (with the exploration where the config gives
    // this controller one), named in the rows.
    const GlobalSearchOptions global = config.options.GlobalSearchFor(name);
    const std::string stage = (global.explore_algorithm.empty()
                                   ? ""
                                   : "NLopt " + global.explore_algorithm + " " +
                                         FormatNumber(global.explore_fraction) + " then ") +
                              "NLopt " + global.algorithm;
    Row pipeline{name, "smctune (" + stage + " -> Ceres)"}, nlopt{name, stage + " alone"},
        cmaes{name, "CMA-ES (pagmo)"}, pso{name, "PSO (pagmo)"};
    std::vector<const Row*> rows;  // the searches run, in the table's order
    for (const auto& [search, row] : {std::pair<const char*, const Row*>{"smctune", &pipeline},
                                      {"nlopt", &nlopt}, {"cmaes", &cmaes}, {"pso", &pso}}) {
      if (runs(search)) rows.push_back(row);
    }
    // Every best point is evaluated again at 100x tighter tolerances (same method): the costs
    // the searches compare are the tuning's, and a search may exploit integration error.
    SimulationOptions tight_simulation = problem.simulation;
    tight_simulation.rel_tol *= 0.01;
    tight_simulation.abs_tol *= 0.01;
    const RobustObjective tight(*controller, set.members, SearchSpace(*controller, problem),
                                tight_simulation, objective_options);
    const auto add = [&](Row* row, const Trace& t) {
      row->traces.push_back(t.best);
      row->tight.push_back(t.best_gains.size() > 0 ? tight.Evaluate(t.best_gains).cost
                                               : std::nan(""));
    };
    for (int seed = 1; seed <= seeds; ++seed) {
      const unsigned useed = static_cast<unsigned>(seed);
      const auto make = [&] {
        return std::make_unique<RobustObjective>(*controller, set.members,
                                                 SearchSpace(*controller, problem),
                                                 problem.simulation, objective_options);
      };
      if (runs("smctune")) {  // smctune's pipeline: Tune on this controller, the seed study's options.
        // The best point is the one the best cost was seen at (in any stage), not the result's
        // tuned gains: a stop at the target can come inside a stage whose end Tune has not
        // accepted yet.
        struct Observer final : TuningObserver {
          Trace* trace = nullptr;
          void OnBestGains(const Gains& gains, double best) override {
            if (trace->best.empty() || best < trace->best.back()) trace->best_gains = gains;
          }
          void OnEvaluation(long evaluations, double best) override { trace->Record(evaluations, best); }
        };
        Trace trace(known, budget);
        Observer observer;
        observer.trace = &trace;
        TuningProblem p = config.problem;
        p.controllers = {name};
        TuningOptions o = config.options;
        o.global.seed = useed;
        o.adversarial.mode = AdversarialMode::kOff;
        o.pareto.enabled = false;
        Tune(p, o, &observer, &trace.stop);
        add(&pipeline, trace);
      }
      if (runs("nlopt")) {  // NLopt alone, the whole budget.
        Trace trace(known, budget);
        auto objective = make();
        objective->set_progress([&](long n, double best) { trace.Record(n, best); });
        objective->set_stop_flag(&trace.stop);
        GlobalSearchOptions g = global;
        g.max_evaluations = budget;
        g.seed = useed;
        trace.best_gains = objective->Decode(RunGlobalSearch(*objective, objective->Encode(published), g).x);
        add(&nlopt, trace);
      }
      const unsigned lambda =
          4u + static_cast<unsigned>(std::floor(3.0 * std::log(controller->num_gains())));
      if (runs("cmaes")) {
        Trace trace(known, budget);
        auto objective = make();
        RunPagmo(objective.get(), &trace, objective->Encode(published), lambda, useed,
                 [&](unsigned s) {
                   const unsigned generations = static_cast<unsigned>(budget / lambda + 1);
                   return pagmo::cmaes(generations, -1, -1, -1, -1, 0.3, 1e-6, 1e-6, false, true, s);
                 });
        add(&cmaes, trace);
      }
      if (runs("pso")) {
        Trace trace(known, budget);
        auto objective = make();
        RunPagmo(objective.get(), &trace, objective->Encode(published), 20u, useed, [&](unsigned s) {
          const unsigned generations = static_cast<unsigned>(budget / 20 + 1);
          return pagmo::pso(generations, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, false, s);
        });
        add(&pso, trace);
      }
      std::fprintf(stderr, "%s %s seed %d:", plant.c_str(), name.c_str(), seed);
      for (const Row* r : rows) {
        std::fprintf(stderr, " %s %zu evaluations, best %.5f;", r->method.c_str(),
                     r->traces.back().size(), r->traces.back().back());
      }
      std::fprintf(stderr, "\n");
    }
    double target = known;
    if (std::isnan(target)) {
      target = HUGE_VAL;
      for (const Row* r : rows) {
        for (const auto& t : r->traces) target = std::min(target, t.back());
      }
    }
    for (const Row* r : rows) {
      std::string per_seed, best, verified;
      std::vector<long> to_target;
      for (std::size_t k = 0; k < r->traces.size(); ++k) {
        const auto& t = r->traces[k];
        to_target.push_back(EvaluationsToTarget(t, target));
        per_seed += (per_seed.empty() ? "" : " ") +
                    (to_target.back() < 0 ? ">" + std::to_string(t.size()) : std::to_string(to_target.back()));
        char b[32];
        std::snprintf(b, sizeof(b), "%s%.5f", best.empty() ? "" : " ", t.back());
        best += b;
        std::snprintf(b, sizeof(b), "%s%.5f", verified.empty() ? "" : " ", r->tight[k]);
        verified += b;
      }
      long median = 0;
      const std::string m = Median(to_target, &median);
      std::printf("| %s | %s | %s | %s | %s | %s | %s |\n", plant.c_str(), name.c_str(),
                  r->method.c_str(), per_seed.c_str(), m.c_str(), best.c_str(), verified.c_str());
    }
    std::printf("(%s, %s: target = 1.01 x %.5f, the best value known, from %s; budget %ld)\n",
                plant.c_str(), set_name.c_str(), target,
                std::isnan(known) ? "the lowest final cost of these runs" : best_source.c_str(),
                budget);
    std::fflush(stdout);
  }
}

}  // namespace
}  // namespace smctune

int main(int argc, char** argv) {
  std::vector<std::string> plants, controllers, searches;
  int seeds = 5;
  long budget = 3000;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
      seeds = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--budget") == 0 && i + 1 < argc) {
      budget = std::atol(argv[++i]);
    } else if (std::strcmp(argv[i], "--controller") == 0 && i + 1 < argc) {
      controllers.push_back(argv[++i]);
    } else if (std::strcmp(argv[i], "--search") == 0 && i + 1 < argc) {
      searches.push_back(argv[++i]);
      const std::string& s = searches.back();
      if (s != "smctune" && s != "nlopt" && s != "cmaes" && s != "pso") {
        std::fprintf(stderr, "--search = %s violates: one of smctune, nlopt, cmaes, pso\n", s.c_str());
        return 2;
      }
    } else if (std::strncmp(argv[i], "--", 2) == 0) {
      std::fprintf(stderr, "%s: an unknown option, or one without its value\n", argv[i]);
      return 2;
    } else {
      plants.push_back(argv[i]);
    }
  }
  if (plants.empty()) plants = {"robot_2dof", "hydraulic_axis"};
  if (seeds < 1 || budget < 1) {
    std::fprintf(stderr, "--seeds and --budget must be >= 1\n");
    return 2;
  }
  try {
    for (const auto& p : plants) smctune::Study(p, controllers, searches, seeds, budget);
  } catch (const smctune::ConfigError& e) {
    std::fprintf(stderr, "smctune_sample_efficiency: %s\n", e.what());
    return 2;
  }
  return 0;
}
