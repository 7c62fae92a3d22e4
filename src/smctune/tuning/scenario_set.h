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

// The tuning set's members (unnormalised, without limits), named scenario by named scenario;
// the first member of each is its nominal one (the paper's truth values clamped into the box).
std::vector<TuningScenario> BuildTuningSet(const TuningProblem& problem);

// One member of a named scenario at the given truth deviations and scenario settings (absent
// ones at their defaults), unnormalised and unconstrained. Throws ConfigError for values the
// plant rejects.
TuningScenario MakeTuningMember(const TuningProblem& problem, const std::string& scenario,
                                std::string label, const ParamValues& truth,
                                const ParamValues& settings);

// "delta = 60 kg": a truth deviation's or scenario setting's value with its SI unit (none for a
// dimensionless "1"), as every label and report line shows a point.
std::string ValueText(const TuningProblem& problem, const std::string& scenario,
                      const std::string& name, double value);

// The label of a sampled member: "tracking, delta = 60 kg" (the scenario, then every truth
// deviation with a range).
std::string SampledLabel(const TuningProblem& problem, const std::string& scenario,
                         const ParamValues& truth);

// The truth deviations of the nominal members.
ParamValues NominalTruth(const TuningProblem& problem);

// The effort limits of one member from the problem's LimitSettings: "published" is the published
// INTSMC gains' effort on that same member (`published`, per input; null: no such limit).
EffortLimits MemberLimits(const TuningProblem& problem, int inputs,
                          const std::vector<InputEffort>* published);
// True if any limit is "published".
bool HasPublishedLimits(const TuningProblem& problem);

// The tuning set normalised by the published INTSMC gains' error measure (per member and
// channel, when problem.normalise) and the published INTSMC's evaluation on it (empty if the
// plant has no published intsmc preset: then problem.normalise is false and no limit is
// "published", ValidateTuningProblem checks it). Every member carries its
// effort limits (MemberLimits); the nominal members (or, with ConstraintScope::kAll, every
// member) are constrained.
struct ScenarioSet {
  std::vector<TuningScenario> members;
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

// Indices of the members of one named scenario.
std::vector<std::size_t> MembersOf(const std::vector<TuningScenario>& members,
                                   const std::string& scenario);

// True if two members are the same case: same scenario, truth deviations and settings.
bool SameCase(const TuningScenario& a, const TuningScenario& b);


}  // namespace smctune
