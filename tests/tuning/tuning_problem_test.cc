// The library refuses, never crashes: a TuningProblem and TuningOptions filled by hand, as a C++
// user fills them, with one field broken at a time, make ValidateTuningProblem /
// ValidateTuningOptions (and Tune, which calls both before anything runs) throw ConfigError
// naming the field's config key, the value and the rule. A crash (an internal check, a null
// dereference, an out-of-range index) ends this test binary: that is the failure it guards.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "smctune/core/config_error.h"
#include "smctune/problems/plant_table.h"
#include "smctune/tuning/scenario_set.h"
#include "smctune/tuning/tune.h"

namespace smctune {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The smallest problem a user writes: a plant, its parameters, a scenario, one uncertainty.
// Every other field (held-out ranges included) keeps its default.
TuningProblem HandFilledProblem() {
  TuningProblem p;
  p.plant = &FindPlant("robot_2dof", "plant");
  p.plant_params = DefaultValues(p.plant->params);
  p.scenario_names = {"tracking"};
  p.uncertainty = {{"m2_scale", {0.8, 1.2}}};
  return p;
}

std::string ErrorOf(const std::function<void()>& call) {
  try {
    call();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no ConfigError)";
}

TEST(TuningProblem, AHandFilledProblemWithDefaultsIsValidAndDrawsTheDeclaredHeldOutRanges) {
  const TuningProblem p = HandFilledProblem();
  EXPECT_NO_THROW(ValidateTuningProblem(p));
  EXPECT_NO_THROW(ValidateTuningOptions(TuningOptions{}));
  // No held-out range given: each is the plant's declared one (DefaultHeldOutRange).
  const auto held_out = BuildHeldOutSet(p);
  ASSERT_EQ(held_out.size(), static_cast<std::size_t>(p.held_out.members));
  for (const auto& spec : p.plant->truth) {
    const auto range = DefaultHeldOutRange(spec);
    for (const auto& m : held_out) {
      const double v = m.truth.at(spec.name);
      EXPECT_GE(v, range.first) << spec.name;
      EXPECT_LE(v, range.second) << spec.name;
    }
  }
}

struct BrokenField {
  const char* name;
  std::function<void(TuningProblem&)> breaks;
  const char* message;  // a part of the error
};

class TuningProblemRefuses : public testing::TestWithParam<BrokenField> {};

TEST_P(TuningProblemRefuses, WithAConfigErrorNamingTheField) {
  TuningProblem p = HandFilledProblem();
  GetParam().breaks(p);
  EXPECT_THAT(ErrorOf([&] { ValidateTuningProblem(p); }), testing::HasSubstr(GetParam().message));
  // Tune validates before it simulates anything.
  EXPECT_THAT(ErrorOf([&] { Tune(p, TuningOptions{}); }), testing::HasSubstr(GetParam().message));
}

INSTANTIATE_TEST_SUITE_P(
    EveryField, TuningProblemRefuses,
    testing::Values(
        BrokenField{"null_plant", [](TuningProblem& p) { p.plant = nullptr; },
                    "TuningProblem::plant is null"},
        BrokenField{"params_missing", [](TuningProblem& p) { p.plant_params.clear(); },
                    "plant.m1 is missing"},
        BrokenField{"param_nan", [](TuningProblem& p) { p.plant_params["m1"] = kNaN; },
                    "plant.m1 = nan violates"},
        BrokenField{"param_unknown", [](TuningProblem& p) { p.plant_params["mass"] = 1; },
                    "plant.mass = 1 violates: unknown parameter"},
        BrokenField{"no_scenarios", [](TuningProblem& p) { p.scenario_names.clear(); },
                    "scenario.names is empty"},
        BrokenField{"unknown_scenario", [](TuningProblem& p) { p.scenario_names = {"dance"}; },
                    "scenario.names = dance violates: scenarios of robot_2dof"},
        BrokenField{"scenario_twice",
                    [](TuningProblem& p) { p.scenario_names = {"tracking", "tracking"}; },
                    "scenario.names = tracking violates: each scenario once"},
        BrokenField{"uncertainty_unknown",
                    [](TuningProblem& p) { p.uncertainty["mass"] = {0, 1}; },
                    "uncertainty.mass = 0 1 violates: a name of the truth deviations"},
        BrokenField{"uncertainty_upside_down",
                    [](TuningProblem& p) { p.uncertainty["m2_scale"] = {1.2, 0.8}; },
                    "uncertainty.m2_scale = 1.2 0.8 violates: lower <= upper"},
        BrokenField{"uncertainty_nan",
                    [](TuningProblem& p) { p.uncertainty["m2_scale"] = {kNaN, 1}; },
                    "uncertainty.m2_scale = nan 1 violates: lower <= upper"},
        BrokenField{"uncertainty_inadmissible",
                    [](TuningProblem& p) { p.uncertainty["m2_scale"] = {-1, 1}; },
                    "uncertainty.m2_scale = -1 violates"},
        BrokenField{"grid_points",
                    [](TuningProblem& p) {
                      p.sampling = Sampling::kGrid;
                      p.grid_points = 1;
                    },
                    "tune.grid_points = 1 violates: a whole number in [2, 100]"},
        BrokenField{"random_samples",
                    [](TuningProblem& p) {
                      p.sampling = Sampling::kRandom;
                      p.random_samples = 0;
                    },
                    "tune.random_samples = 0 violates: a whole number in [1, 100000]"},
        BrokenField{"list_empty", [](TuningProblem& p) { p.sampling = Sampling::kList; },
                    "tune.sampling = list needs members"},
        BrokenField{"list_unknown",
                    [](TuningProblem& p) {
                      p.sampling = Sampling::kList;
                      p.listed = {{"heavy", {{"mass", 2}}}};
                    },
                    "scenario_set.heavy sets mass, which is not a truth deviation"},
        BrokenField{"no_controllers", [](TuningProblem& p) { p.controllers.clear(); },
                    "tune.controllers is empty"},
        BrokenField{"unknown_controller", [](TuningProblem& p) { p.controllers = {"lqr"}; },
                    "tune.controllers = lqr violates: valid choices are"},
        BrokenField{"controller_twice",
                    [](TuningProblem& p) { p.controllers = {"intsmc", "intsmc"}; },
                    "tune.controllers = intsmc violates: each controller once"},
        BrokenField{"smoothing_width",
                    [](TuningProblem& p) { p.controller_options.smoothing_width = -1; },
                    "controller.smoothing_width = -1 violates"},
        BrokenField{"bounds_controller",
                    [](TuningProblem& p) { p.bounds["lqr"]["K"] = {1, 2}; },
                    "bounds.lqr = (given) violates: a controller name"},
        BrokenField{"bounds_gain",
                    [](TuningProblem& p) { p.bounds["intsmc"]["gamma"] = {1, 2}; },
                    "bounds.intsmc.gamma = (given) violates: a gain of intsmc"},
        BrokenField{"bounds_upside_down",
                    [](TuningProblem& p) { p.bounds["intsmc"]["K"] = {100, 1}; },
                    "bounds.intsmc.K = 100 1 violates: lower < upper"},
        BrokenField{"scale_gain",
                    [](TuningProblem& p) { p.scales["ntsmc"]["gamma"] = GainScale::kLog; },
                    "scale.ntsmc.gamma = (given) violates: a gain of ntsmc"},
        BrokenField{"start_size",
                    [](TuningProblem& p) { p.start["intsmc"] = Gains::Ones(2); },
                    "start.intsmc = 2 gains violates: 5 gains, in the order"},
        BrokenField{"start_nan",
                    [](TuningProblem& p) {
                      p.start["ntsmc"] = Gains::Ones(3);
                      p.start["ntsmc"][0] = kNaN;
                    },
                    "start.ntsmc.beta = nan violates"},
        BrokenField{"start_controller",
                    [](TuningProblem& p) { p.start["lqr"] = Gains::Ones(1); },
                    "start.lqr = (given) violates: a controller name"},
        BrokenField{"cvar_level", [](TuningProblem& p) { p.objective.cvar_level = 1; },
                    "tune.cvar_level = 1 violates"},
        BrokenField{"failure_penalty", [](TuningProblem& p) { p.objective.failure_penalty = kInf; },
                    "tune.failure_penalty = inf violates"},
        BrokenField{"constraint_weight", [](TuningProblem& p) { p.objective.constraint_weight = 0; },
                    "tune.constraint_weight = 0 violates"},
        BrokenField{"work_limit_factor",
                    [](TuningProblem& p) { p.objective.work_limit_factor = 0.5; },
                    "tune.work_limit_factor = 0.5 violates"},
        BrokenField{"limit_tolerance", [](TuningProblem& p) { p.objective.limit_tolerance = -1; },
                    "constraints.tolerance = -1 violates"},
        BrokenField{"limit_count",
                    [](TuningProblem& p) {
                      p.max_abs_u = {LimitSetting::Kind::kValue, {1, 2, 3}};
                    },
                    "constraints.max_abs_u = 1, 2, 3 violates: published, none, or numbers"},
        BrokenField{"limit_negative",
                    [](TuningProblem& p) { p.rms_u = {LimitSetting::Kind::kValue, {-1}}; },
                    "constraints.rms_u = -1 violates: numbers >= 0"},
        BrokenField{"limit_empty",
                    [](TuningProblem& p) { p.saturated_fraction = {LimitSetting::Kind::kValue, {}}; },
                    "constraints.saturated_fraction = (no values) violates"},
        BrokenField{"requirements_scenario",
                    [](TuningProblem& p) { p.requirements["dance"] = Requirements{}; },
                    "requirements.dance = (given) violates: a tuned scenario"},
        BrokenField{"requirement_negative",
                    [](TuningProblem& p) { p.requirements["tracking"].overshoot = -1; },
                    "requirements.tracking.overshoot = -1 violates"},
        BrokenField{"simulation_rel_tol", [](TuningProblem& p) { p.simulation.rel_tol = 0; },
                    "simulation.rel_tol = 0 violates"},
        BrokenField{"simulation_output", [](TuningProblem& p) { p.simulation.output_interval_s = kNaN; },
                    "simulation.output_interval_s = nan violates"},
        BrokenField{"simulation_steps", [](TuningProblem& p) { p.simulation.max_num_steps = 0; },
                    "simulation.max_num_steps = 0 violates"},
        BrokenField{"held_out_members", [](TuningProblem& p) { p.held_out.members = 1; },
                    "held_out.members = 1 violates: a whole number in [2, 10000]"},
        BrokenField{"held_out_unknown",
                    [](TuningProblem& p) { p.held_out.truth["mass"] = {0, 1}; },
                    "held_out.mass = 0 1 violates: a name of the truth deviations"},
        BrokenField{"held_out_upside_down",
                    [](TuningProblem& p) { p.held_out.truth["m2_scale"] = {2, 1}; },
                    "held_out.m2_scale = 2 1 violates: lower <= upper"},
        BrokenField{"held_out_scenario",
                    [](TuningProblem& p) { p.held_out.settings["dance"]["q1_0"] = {0, 1}; },
                    "held_out.dance = (ranges) violates: a scenario of robot_2dof"},
        BrokenField{"held_out_setting",
                    [](TuningProblem& p) { p.held_out.settings["tracking"]["speed"] = {0, 1}; },
                    "held_out.tracking.speed = 0 1 violates: a name of the settings"},
        BrokenField{"held_out_fixed_at_tuning",
                    [](TuningProblem& p) {
                      for (const auto& spec : p.plant->truth) {
                        p.held_out.truth[spec.name] = {spec.default_value, spec.default_value};
                      }
                      for (const auto& spec : p.plant->FindScenario("tracking", "s").params) {
                        p.held_out.settings["tracking"][spec.name] = {spec.default_value,
                                                                     spec.default_value};
                      }
                    },
                    "the held-out set must be disjoint from the tuning set"}),
    [](const testing::TestParamInfo<BrokenField>& param) { return param.param.name; });

struct BrokenOption {
  const char* name;
  std::function<void(TuningOptions&)> breaks;
  const char* message;
};

class TuningOptionsRefuse : public testing::TestWithParam<BrokenOption> {};

TEST_P(TuningOptionsRefuse, WithAConfigErrorNamingTheField) {
  TuningOptions o;
  GetParam().breaks(o);
  EXPECT_THAT(ErrorOf([&] { ValidateTuningOptions(o); }), testing::HasSubstr(GetParam().message));
  EXPECT_THAT(ErrorOf([&] { Tune(HandFilledProblem(), o); }),
              testing::HasSubstr(GetParam().message));
}

INSTANTIATE_TEST_SUITE_P(
    EveryField, TuningOptionsRefuse,
    testing::Values(
        BrokenOption{"algorithm", [](TuningOptions& o) { o.global.algorithm = "GN_MAGIC"; },
                     "global.algorithm = GN_MAGIC violates: valid choices are"},
        BrokenOption{"max_evaluations", [](TuningOptions& o) { o.global.max_evaluations = 0; },
                     "global.max_evaluations = 0 violates"},
        BrokenOption{"max_time", [](TuningOptions& o) { o.global.max_time_s = kNaN; },
                     "global.max_time_s = nan violates"},
        BrokenOption{"xtol", [](TuningOptions& o) { o.global.xtol_rel = -1; },
                     "global.xtol_rel = -1 violates"},
        BrokenOption{"population", [](TuningOptions& o) { o.global.population = -1; },
                     "global.population = -1 violates"},
        BrokenOption{"restarts", [](TuningOptions& o) { o.global.restarts = 0; },
                     "global.restarts = 0 violates"},
        BrokenOption{"explore", [](TuningOptions& o) { o.global.explore_algorithm = "GN_MAGIC"; },
                     "global.explore = GN_MAGIC violates"},
        BrokenOption{"explore_fraction", [](TuningOptions& o) { o.global.explore_fraction = 1; },
                     "global.explore_fraction = 1 violates"},
        BrokenOption{"starts", [](TuningOptions& o) { o.global.candidates = 0; },
                     "local.starts = 0 violates: a whole number in [1, 100]"},
        BrokenOption{"start_separation",
                     [](TuningOptions& o) { o.global.candidate_separation = 2; },
                     "local.start_separation = 2 violates"},
        BrokenOption{"max_iterations", [](TuningOptions& o) { o.local.max_iterations = 0; },
                     "local.max_iterations = 0 violates"},
        BrokenOption{"function_tolerance",
                     [](TuningOptions& o) { o.local.function_tolerance = 0; },
                     "local.function_tolerance = 0 violates"},
        BrokenOption{"relative_step", [](TuningOptions& o) { o.local.relative_step = 0.5; },
                     "local.relative_step = 0.5 violates"},
        BrokenOption{"fallback", [](TuningOptions& o) { o.local_fallback = "LN_MAGIC"; },
                     "local.fallback = LN_MAGIC violates: valid choices are: none,"},
        BrokenOption{"polish_algorithm", [](TuningOptions& o) { o.polish_algorithm = "LN_MAGIC"; },
                     "local.polish_algorithm = LN_MAGIC violates"},
        BrokenOption{"polish_evaluations", [](TuningOptions& o) { o.polish_evaluations = -1; },
                     "local.polish_evaluations = -1 violates"},
        BrokenOption{"polish_step", [](TuningOptions& o) { o.polish_step = 0; },
                     "local.polish_step = 0 violates"},
        BrokenOption{"polish_form",
                     [](TuningOptions& o) {
                       o.polish_constrained = true;
                       o.polish_evaluations = 10;
                     },
                     "local.polish_form = constrained violates: local.polish_algorithm = LN_COBYLA"},
        BrokenOption{"local_rel_tol", [](TuningOptions& o) { o.local_rel_tol = 0.1; },
                     "local.rel_tol = 0.1 violates"},
        BrokenOption{"local_abs_tol", [](TuningOptions& o) { o.local_abs_tol = kNaN; },
                     "local.abs_tol = nan violates"},
        BrokenOption{"controller_stages_name",
                     [](TuningOptions& o) { o.controller_stages["lqr"] = SearchStages{}; },
                     "search.lqr = (stages) violates: a controller name"},
        BrokenOption{"controller_stages_field",
                     [](TuningOptions& o) {
                       o.controller_stages["ntsmc"] = o;
                       o.controller_stages["ntsmc"].local.max_iterations = 0;
                     },
                     "search.ntsmc.local.max_iterations = 0 violates"},
        BrokenOption{"explore_controllers",
                     [](TuningOptions& o) { o.explore_controllers = {"lqr"}; },
                     "global.explore_controllers = lqr violates"},
        BrokenOption{"searches", [](TuningOptions& o) { o.searches = 0; },
                     "tune.searches = 0 violates: a whole number in [1, 100]"},
        BrokenOption{"agreeing", [](TuningOptions& o) { o.agreeing = 7; },
                     "tune.agreeing = 7 violates: at most tune.searches = 6"},
        BrokenOption{"budget_growth", [](TuningOptions& o) { o.budget_growth = 0.5; },
                     "tune.budget_growth = 0.5 violates: 1 <= tune.budget_growth <= 16"},
        BrokenOption{"last_budget",
                     [](TuningOptions& o) {
                       o.searches = 100;
                       o.budget_growth = 16;
                     },
                     "tune.budget_growth = 16 violates: global.max_evaluations x"},
        BrokenOption{"agreement", [](TuningOptions& o) { o.agreement = 0; },
                     "tune.agreement = 0 violates"},
        BrokenOption{"adversarial_algorithm",
                     [](TuningOptions& o) { o.adversarial.search.algorithm = "GN_MAGIC"; },
                     "adversarial.algorithm = GN_MAGIC violates"},
        BrokenOption{"adversarial_evaluations",
                     [](TuningOptions& o) { o.adversarial.search.max_evaluations = 0; },
                     "adversarial.max_evaluations = 0 violates"},
        BrokenOption{"adversarial_tolerance",
                     [](TuningOptions& o) { o.adversarial.tolerance = kNaN; },
                     "adversarial.tolerance = nan violates"},
        BrokenOption{"adversarial_rounds", [](TuningOptions& o) { o.adversarial.max_rounds = 0; },
                     "adversarial.max_rounds = 0 violates"},
        BrokenOption{"adversarial_refine",
                     [](TuningOptions& o) { o.adversarial.refine_evaluations = -1; },
                     "adversarial.refine_evaluations = -1 violates"},
        BrokenOption{"accuracy_factor", [](TuningOptions& o) { o.accuracy_factor = 1; },
                     "tune.accuracy_factor = 1 violates"},
        BrokenOption{"accuracy_bound", [](TuningOptions& o) { o.accuracy_bound = 0; },
                     "tune.accuracy_bound = 0 violates"},
        BrokenOption{"threads", [](TuningOptions& o) { o.threads = 0; },
                     "tune.threads = 0 violates: a whole number in [1, 1024]"},
        BrokenOption{"pareto_iterations", [](TuningOptions& o) { o.pareto.max_iterations = 0; },
                     "pareto.max_iterations = 0 violates"},
        BrokenOption{"pareto_factors_empty", [](TuningOptions& o) { o.pareto.factors.clear(); },
                     "pareto.factors = (none) violates"},
        BrokenOption{"pareto_factors_negative",
                     [](TuningOptions& o) { o.pareto.factors = {0.5, -1}; },
                     "pareto.factors = 0.5, -1 violates"}),
    [](const testing::TestParamInfo<BrokenOption>& param) { return param.param.name; });

}  // namespace
}  // namespace smctune
