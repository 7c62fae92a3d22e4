#pragma once
// The findings a report's summary states about a tuning result, each checked on every member,
// scenario or gain set it names: broken effort limits and saturated time on any tuning-set
// member, the accuracy guard, the searches and tuned gains at a search bound. A finding that
// something is wrong starts with a bold phrase; the positive statements ("every gain set is
// within every effort limit on all 4 members") appear only when they hold.

#include <string>
#include <vector>

#include "smctune/objective/robust_objective.h"
#include "smctune/tuning/tune.h"

namespace smctune {

// Every effort limit broken by every gain set on every member, and every member with saturated
// time, one line per gain set.
std::vector<std::string> LimitFindings(const TuningResult& result);

// One group of reported numbers the accuracy guard checked, e.g. what = "tuned_intsmc's
// held-out RMSEs".
struct GuardedNumbers {
  std::string gain_set;
  std::string what;
  AccuracyCheck check;
};
// The accuracy guard: a bold line per flagged group, or one line stating what was checked
// against which `references` (AccuracyReferences' labels) and the largest difference found when
// none is flagged (nothing if no check ran).
std::vector<std::string> AccuracyFindings(const std::vector<GuardedNumbers>& groups,
                                          const std::vector<std::string>& references);
// The groups of a result: per gain set its tuning-set RMSEs and its adversarial worst cases
// (merged over rounds and scenarios).
std::vector<GuardedNumbers> TuningGuards(const TuningResult& result);

// A tuned gain within `fraction` of its search range (in search coordinates: ln g for
// log-scaled gains) of a bound: "widening the bound may improve the result".
constexpr double kBindingFraction = 0.01;
std::vector<std::string> BoundFindings(const TuningResult& result,
                                       const std::vector<std::vector<SearchDimension>>& spaces);

// Per tuned set with several searches (TuningOptions::searches): whether they agreed, with the
// spread and the seeds, and in bold when they did not (the answer then depends on the seed).
std::vector<std::string> SearchFindings(const TuningResult& result);

// "max |u| on regulation, delta = 60: 10 V > 1.787 V (+460 %)".
std::string DescribeBreak(const LimitBreak& b, const std::string& member_label,
                          const TuningResult& result);

}  // namespace smctune
