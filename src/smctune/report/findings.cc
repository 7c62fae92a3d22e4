#include "smctune/report/findings.h"

#include <algorithm>
#include <map>

#include <cmath>

#include "smctune/core/violations.h"

namespace smctune {
namespace {

std::string Sig(double v, int digits = 4) {
  return std::isfinite(v) ? FormatSignificant(v, digits) : std::string("—");
}

std::string LimitLabel(const std::string& limit, const std::string& input) {
  if (limit == "max_abs") return "max |" + input + "|";
  if (limit == "rms") return "RMS " + input;
  if (limit == "total_variation_per_s") return "TV/s of " + input;
  if (limit == "command_range") return "command " + input + "_cmd outside the range of " + input;
  return "saturated fraction of " + input;
}

std::string LimitUnit(const std::string& limit, const std::string& unit) {
  if (limit == "total_variation_per_s") return " " + unit + "/s";
  if (limit == "saturated_fraction") return "";
  return " " + unit;
}

}  // namespace

std::string DescribeBreak(const LimitBreak& b, const std::string& member_label,
                          const TuningResult& result) {
  const auto j = static_cast<std::size_t>(b.input);
  const std::string unit = LimitUnit(b.limit, result.input_units[j]);
  std::string text = LimitLabel(b.limit, result.input_names[j]) + " on " + member_label + ": ";
  if (b.limit == "saturated_fraction") {
    return text + FormatFixed(100 * b.value, 2) + " % of the time > " +
           FormatFixed(100 * b.bound, 2) + " %";
  }
  if (b.limit == "command_range") {
    return text + "by up to " + Sig(b.excess) + " " + result.input_units[j] + " (" +
           FormatFixed(100 * b.value, 2) + " % of the range's scale)";
  }
  text += Sig(b.value) + unit + " > " + Sig(b.bound) + unit;
  if (b.bound > 0) text += " (+" + FormatFixed(100 * (b.value / b.bound - 1), 2) + " %)";
  return text;
}

std::vector<std::string> LimitFindings(const TuningResult& result) {
  std::vector<std::string> lines;
  bool any = false;
  for (const auto& g : result.gain_sets) {
    const auto& e = g.evaluation;
    if (!e.failures.empty()) {  // no effort and no response where a run failed: nothing checked
      any = true;
      std::string line = "**" + g.name + "'s run fails on " + std::to_string(e.failures.size()) +
                         " of " + std::to_string(result.members.size()) + " members**, where no "
                         "limit or requirement can be checked:";
      for (std::size_t k = 0; k < e.failures.size(); ++k) line += (k ? "; " : " ") + e.failures[k];
      lines.push_back(line + ".");
    }
    if (!e.breaks.empty()) {
      any = true;
      std::string line = "**" + g.name + " breaks " + std::to_string(e.breaks.size()) +
                         " effort limit" + (e.breaks.size() > 1 ? "s" : "") + "**:";
      for (std::size_t k = 0; k < e.breaks.size(); ++k) {
        const auto& b = e.breaks[k];
        line += (k ? "; " : " ") +
                DescribeBreak(b, result.members[static_cast<std::size_t>(b.member)].label, result);
      }
      lines.push_back(line + ".");
    }
    if (!e.requirement_breaks.empty()) {
      any = true;
      std::string line = "**" + g.name + " misses " + std::to_string(e.requirement_breaks.size()) +
                         " requirement" + (e.requirement_breaks.size() > 1 ? "s" : "") + "**:";
      for (std::size_t k = 0; k < e.requirement_breaks.size(); ++k) {
        const auto& b = e.requirement_breaks[k];
        const auto c = static_cast<std::size_t>(b.input);
        const std::string unit = b.limit == "overshoot" ? ""
                                 : b.limit == "settling_time_s" ? " s"
                                                               : " " + result.output_units[c];
        line += (k ? "; " : " ") + b.limit + " of " + result.output_names[c] + " on " +
                result.members[static_cast<std::size_t>(b.member)].label + ": " + Sig(b.value) +
                unit + " > " + Sig(b.bound) + unit;
      }
      lines.push_back(line + ".");
    }
    std::string saturated;
    int count = 0;  // members, each once however many of its inputs saturate
    for (std::size_t s = 0; s < e.effort.size(); ++s) {
      bool member_saturates = false;
      for (std::size_t j = 0; j < e.effort[s].size(); ++j) {
        const double f = e.effort[s][j].saturated_fraction;
        if (f > 0) {
          count += !member_saturates;
          member_saturates = true;
          saturated += (saturated.empty() ? " " : "; ") + result.input_names[j] + " on " +
                       result.members[s].label + ": " + FormatFixed(100 * f, 2) + " % of the time";
        }
      }
    }
    if (count > 0) {
      any = true;
      lines.push_back("**" + g.name + " saturates the input on " + std::to_string(count) +
                      " member" + (count > 1 ? "s" : "") + "**:" + saturated + ".");
    }
  }
  if (!any && !result.members.empty()) {
    lines.push_back("Every gain set is within every effort limit and requirement (to the "
                    "tolerance) on all " +
                    std::to_string(result.members.size()) +
                    " tuning-set members, and none saturates an input.");
  }
  return lines;
}

std::vector<GuardedNumbers> TuningGuards(const TuningResult& result) {
  std::vector<GuardedNumbers> groups;
  for (const auto& g : result.gain_sets) {
    if (g.accuracy.run) groups.push_back({g.name, "RMSEs on the tuning set", g.accuracy});
    AccuracyCheck worst_cases;
    for (const auto& round : result.adversarial) {
      for (const auto& f : round.findings) {
        if (f.gain_set == g.name) MergeAccuracyCheck(f.accuracy, &worst_cases);
      }
    }
    if (worst_cases.run) groups.push_back({g.name, "adversarial worst cases", worst_cases});
  }
  // The sweep points of the accuracy-effort front (the published and tuned sets' points are
  // their tuning-set evaluations, checked above).
  std::map<std::string, AccuracyCheck> front;
  for (const auto& p : result.pareto.points) {
    if (p.gain_set.empty()) MergeAccuracyCheck(p.accuracy, &front[p.controller]);
  }
  for (const auto& [controller, check] : front) {
    if (check.run) groups.push_back({controller, "Pareto front points", check});
  }
  return groups;
}

std::vector<std::string> AccuracyFindings(const std::vector<GuardedNumbers>& groups,
                                          const std::vector<std::string>& references) {
  std::vector<std::string> lines;
  const GuardedNumbers* largest = nullptr;
  std::vector<std::string> kinds;
  int compared = 0;
  const auto add = [](std::vector<std::string>* list, const std::string& item) {
    if (std::find(list->begin(), list->end(), item) == list->end()) list->push_back(item);
  };
  for (const auto& group : groups) {
    const AccuracyCheck& a = group.check;
    if (!a.run) continue;
    compared += a.compared;
    add(&kinds, group.what);
    if (a.flagged) {
      lines.push_back("**Accuracy guard: " + group.gain_set + "'s " + group.what +
                      " are not confirmed**: " + a.note + " (bound " + Sig(a.bound) +
                      "); tighten simulation.rel_tol or change simulation.method.");
    }
    if (largest == nullptr || a.max_relative_difference > largest->check.max_relative_difference) {
      largest = &group;
    }
  }
  if (lines.empty() && largest != nullptr) {
    std::string covered;
    for (std::size_t k = 0; k < kinds.size(); ++k) {
      covered += (k == 0 ? "" : k + 1 == kinds.size() ? " and " : ", ") + kinds[k];
    }
    std::string against;
    for (std::size_t k = 0; k < references.size(); ++k) against += (k ? "; " : "") + references[k];
    const AccuracyCheck& a = largest->check;
    // `compared` counts each number once per reference setting.
    lines.push_back("Accuracy guard: " + std::to_string(compared) + " comparison" +
                    (compared == 1 ? "" : "s") + " of reported numbers (every gain set's " + covered + ") with the same runs simulated "
                    "again (" + against + (references.size() > 1 ? ": each number at each" : "") +
                    "); the largest relative difference is " + Sig(a.max_relative_difference, 2) +
                    " (" + a.where + ", " + largest->gain_set + "), within the bound " +
                    Sig(a.bound) + ".");
  }
  return lines;
}

namespace {
std::string Percent(double fraction) { return FormatSignificant(100 * fraction, 2) + " %"; }
}  // namespace

std::vector<std::string> SearchFindings(const TuningResult& result) {
  std::vector<std::string> lines;
  for (const auto& set : result.gain_sets) {
    if (!set.tuned || set.searches.empty()) continue;
    const SearchAgreement& a = set.agreement;
    std::string seeds, costs;
    for (const auto& s : set.searches) {
      seeds += (seeds.empty() ? "" : ", ") + std::to_string(s.seed);
      costs += (costs.empty() ? "" : ", ") + Sig(s.cost, 5);
    }
    const std::string runs = std::to_string(set.searches.size()) + " independent searches (seeds " +
                             seeds + "; lowest costs " + costs + ")";
    const std::string spread = std::isfinite(a.spread) ? Percent(a.spread) : std::string("n/a");
    if (a.reached) {
      lines.push_back(set.name + ": " + runs + "; the lowest " + std::to_string(a.agreeing) +
                      " agree within " + spread + " (tolerance " + Percent(a.tolerance) +
                      "); the lowest search's point is the tuned set, unless the gains it "
                      "started from cost less.");
    } else {
      lines.push_back("**" + set.name + ": the searches did not agree**: " + runs + "; the lowest " +
                      std::to_string(a.agreeing) + " lie " + spread + " apart (tolerance " +
                      Percent(a.tolerance) + "), so the tuned set may depend on the seed: raise "
                      "global.max_evaluations or tune.searches.");
    }
  }
  return lines;
}

std::vector<std::string> BoundFindings(const TuningResult& result,
                                       const std::vector<std::vector<SearchDimension>>& spaces) {
  std::vector<std::string> lines;
  for (std::size_t g = 0; g < result.gain_sets.size(); ++g) {
    const auto& set = result.gain_sets[g];
    if (!set.tuned) continue;
    std::string at;
    int count = 0;
    for (std::size_t i = 0; i < spaces[g].size(); ++i) {
      const auto& d = spaces[g][i];
      const double v = set.gains[static_cast<Eigen::Index>(i)];
      auto coordinate = [&](double x) { return d.Coordinate(x); };
      const double width = coordinate(d.upper) - coordinate(d.lower);
      for (const bool upper : {false, true}) {
        const double bound = upper ? d.upper : d.lower;
        if (std::abs(coordinate(v) - coordinate(bound)) <= kBindingFraction * width) {
          ++count;
          at += (at.empty() ? " " : ", ") + d.name + " = " + Sig(v, 5) + " at its " +
                (upper ? "upper" : "lower") + " bound " + Sig(bound, 5);
        }
      }
    }
    if (count > 0) {
      lines.push_back("**" + set.name + " has " + std::to_string(count) + " gain" +
                      (count > 1 ? "s" : "") + " at a search bound**:" + at +
                      " (within 1 % of the search range); widening the bound may improve the "
                      "result.");
    }
  }
  return lines;
}

}  // namespace smctune
