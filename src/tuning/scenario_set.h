#pragma once
// The scenario sets of a tuning problem: the tuning set (uncertainty box sampled at corners, a
// grid or random points, plus the nominal point, for every named scenario), its normalisation by
// the published INTSMC gains with the effort limits, and the held-out set (seeded Latin
// hypercube, disjoint from the tuning set).

#include <map>
#include <string>
#include <vector>

#include "smctune/tuning/tuning_problem.h"

namespace smctune {

// The tuning set's members (unnormalised). The first member is the nominal one.
std::vector<TuningScenario> BuildTuningSet(const TuningProblem& problem);

// The tuning set normalised by the published INTSMC gains (per member and channel, when
// problem.normalise), with the effort limits, and the published INTSMC's evaluation on it.
struct ScenarioSet {
  std::vector<TuningScenario> members;
  EffortLimits limits;
  GainEvaluation published_intsmc;
};
// Throws std::runtime_error if the published INTSMC gains fail on the set.
ScenarioSet BuildNormalisedScenarioSet(const TuningProblem& problem, int threads);

// The held-out set (see HeldOutOptions) of problem.scenario_names. Each member is normalised
// like the tuning set's first member of the same scenario (`tuning_normalisation[name]`, per
// channel; 1 when absent), so a score of 1 means "as good as the published INTSMC gains on the
// nominal scenario". The first member is marked nominal. Throws ConfigError for settings the
// plant rejects and if a member coincides with a member of the tuning set.
std::vector<TuningScenario> BuildHeldOutSet(
    const TuningProblem& problem,
    const std::map<std::string, std::vector<double>>& tuning_normalisation = {});

// True if two members are the same case: same scenario, truth deviations and settings.
bool SameCase(const TuningScenario& a, const TuningScenario& b);

// No limit on any of `inputs` inputs.
EffortLimits NoLimits(int inputs);

}  // namespace smctune
