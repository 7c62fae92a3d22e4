#include "smctune/report/markdown.h"

#include "smctune/report/html.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "smctune/core/atomic_file.h"
#include "smctune/report/figures.h"
#include "smctune/report/findings.h"
#include "smctune/report/trajectory_csv.h"

namespace smctune {
namespace {

constexpr double kStationarySensitivity = 0.05;  // |d ln J / d ln g| below this: stationary
constexpr double kCollinearComponent = 0.3;   // |component| of a direction that "involves" a gain
constexpr double kCostRise = 0.01;            // the cost rise the direction factors refer to

std::string Sig(double v, int digits = 4) {
  return std::isfinite(v) ? FormatSignificant(v, digits) : std::string("—");
}

std::string Percent(double fraction) { return FormatFixed(100 * fraction, 1) + " %"; }

// The worst RMSE of channel c over the tuning members, NaN where a member's run failed: its
// RMSE was not measured, so the worst over the members is not known.
double WorstRmse(const GainSetResult& g, std::size_t c) {
  double worst = 0;
  for (const auto& r : g.evaluation.rmse) {
    const double v = c < r.size() ? r[c] : HUGE_VAL;
    if (std::isnan(v)) return v;
    worst = std::max(worst, v);
  }
  return worst;
}

// WorstRmse as text: the value and unit, or where the set fails.
std::string WorstRmseText(const GainSetResult& g, std::size_t c, const std::string& unit,
                          std::size_t members) {
  const double worst = WorstRmse(g, c);
  return std::isnan(worst) ? ObjectiveSummary(g.evaluation, members) : Sig(worst) + " " + unit;
}

std::vector<std::vector<SearchDimension>> Spaces(const ReportData& data) {
  std::vector<std::vector<SearchDimension>> spaces;
  for (const auto& g : data.sets) spaces.push_back(g.space);
  return spaces;
}

std::string GainValues(const GainSetResult& g) {
  std::string s;
  for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
    s += (i ? ", " : "") + g.gain_names[i] + " = " +
         Sig(g.gains[static_cast<Eigen::Index>(i)], 5);
  }
  return s;
}

// ---- report.md sections, in order ------------------------------------------------------------

// Per tuned set and integrator setting: what its tuning's member runs cost by outcome, failing
// trial points against successful ones (gains.json timing.<set>_runs).
std::vector<std::string> RunCostNotes(const TuningResult& tuned) {
  std::vector<std::string> notes;
  const auto ms = [](double total_s, long n) { return Sig(1e3 * total_s / static_cast<double>(n), 3) + " ms"; };
  for (const auto& g : tuned.gain_sets) {
    for (const auto& s : g.runs) {
      if (s.ok == 0) continue;
      std::string line = g.name + "'s tuning runs (" + s.settings + "): " + std::to_string(s.ok) +
                         " succeeded (mean " + ms(s.ok_s, s.ok) + ")";
      if (s.failed > 0) {
        line += ", " + std::to_string(s.failed) + " failed (mean " + ms(s.failed_s, s.failed) +
                ", " + Sig((s.failed_s / s.failed) / (s.ok_s / s.ok), 3) +
                "x a successful one; the longest " + ms(s.failed_max_s, 1) + ")";
      }
      if (s.abandoned > 0) {
        line += ", " + std::to_string(s.abandoned) + " cut short beside a failed member (mean " +
                ms(s.abandoned_s, s.abandoned) + ")";
      }
      notes.push_back(line + ".");
    }
  }
  return notes;
}

// The gain sets in the card's order: the tuned ones by robust objective, then the others.
std::vector<std::size_t> CardOrder(const std::vector<ReportGainSet>& sets) {
  std::vector<std::size_t> order(sets.size());
  for (std::size_t g = 0; g < sets.size(); ++g) order[g] = g;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const GainSetResult& x = *sets[a].result;
    const GainSetResult& y = *sets[b].result;
    if (x.tuned != y.tuned) return x.tuned;
    return x.tuned && x.evaluation.cost < y.evaluation.cost;
  });
  return order;
}

// The largest effort / limit over the members that ran and their inputs, with its measure
// ("99.8 % of RMS u"), or "" where no limit applies.
std::string LargestEffortShare(const GainSetResult& g, const TuningResult& tuned) {
  const char* names[] = {"max \\|u\\|", "RMS u", "TV/s of u"};  // EffortLimitNames() 0..2, as cells
  double worst = -1;
  int which = 0;
  for (int k = 0; k < 3; ++k) {
    for (std::size_t m = 0; m < tuned.members.size() && m < g.evaluation.effort.size(); ++m) {
      const auto& limit = tuned.members[m].limits.*LimitMember(k);
      for (std::size_t j = 0; j < limit.size() && j < g.evaluation.effort[m].size(); ++j) {
        const double share = g.evaluation.effort[m][j].*EffortMember(k) / limit[j];
        if (limit[j] > 0 && share > worst) {
          worst = share;
          which = k;
        }
      }
    }
  }
  return worst < 0 ? "" : Percent(worst) + " of " + names[which];
}

// Every gain set on the adversarial cases, for the card and the notes: where the set to use
// fails, breaks a limit or is beaten by another set (beyond the score tolerance) the case bears
// on the choice (a card finding); that every set does worse there than on its own tuning members
// is true of any box wider than its samples (a note).
void AdversarialCaseLines(const ReportData& data, const GainSetResult* use,
                          std::vector<std::string>* card, std::vector<std::string>* notes) {
  const AdversarialCases& cases = data.adversarial;
  if (cases.empty()) return;
  const TuningResult& tuned = *data.tuning;
  const std::vector<ReportGainSet>& sets = data.sets;
  const std::size_t n = cases.findings.size();
  const std::string of = " of " + std::to_string(n) + " adversarial cases";
  for (std::size_t g = 0; g < sets.size(); ++g) {
    const GainSetResult& set = *sets[g].result;
    const GainEvaluation& e = cases.evaluations[g];
    const bool chosen = &set == use;
    const std::string open = chosen ? "**" : "", close = chosen ? "**" : "";
    std::vector<std::string>* out = chosen ? card : notes;
    if (!e.failures.empty()) {
      out->push_back(open + set.name + " fails on " + std::to_string(e.failures.size()) + of +
                     close + " (first: " + e.failures.front() + ").");
    }
    if (!e.breaks.empty()) {
      std::vector<bool> broken(n, false);
      const LimitBreak* largest = &e.breaks.front();
      const auto excess = [](const LimitBreak& b) { return b.bound > 0 ? b.value / b.bound : HUGE_VAL; };
      for (const auto& b : e.breaks) {
        broken[static_cast<std::size_t>(b.member)] = true;
        if (excess(b) > excess(*largest)) largest = &b;
      }
      out->push_back(open + set.name + " breaks an effort limit on " +
                     std::to_string(std::count(broken.begin(), broken.end(), true)) + of + close +
                     " (the largest excess: " +
                     DescribeBreak(*largest,
                                   cases.members[static_cast<std::size_t>(largest->member)].label,
                                   tuned) +
                     ").");
    }
  }
  if (use == nullptr) return;
  std::size_t u = 0;
  while (sets[u].result != use) ++u;
  const auto& own = cases.evaluations[u].scenario_score;
  const double tolerance = data.score_tolerance;
  // What beats the set to use on each case, cases at the same point (several sets' worst cases
  // can coincide) merged into one entry naming every set they are the worst case of.
  std::vector<std::string> beaten, beaten_whose;
  std::size_t beaten_cases = 0;
  for (std::size_t k = 0; k < n; ++k) {
    std::size_t best = u;
    for (std::size_t g = 0; g < sets.size(); ++g) {
      const double s = cases.evaluations[g].scenario_score[k];
      const double b = cases.evaluations[best].scenario_score[k];
      if (std::isfinite(s) && (!std::isfinite(b) || s < b)) best = g;
    }
    const double a = own[k], b = cases.evaluations[best].scenario_score[k];
    if (best != u && (!std::isfinite(a) || b * (1 + tolerance) < a)) {
      ++beaten_cases;
      const std::string text =
          sets[best].result->name + " scores " + Sig(b) + " against " +
          (std::isfinite(a) ? Sig(a) + " (x" + Sig(a / b, 3) + ")" : "a failed run") + " on " +
          cases.members[k].label;
      const auto same = std::find(beaten.begin(), beaten.end(), text);
      if (same != beaten.end()) {
        beaten_whose[static_cast<std::size_t>(same - beaten.begin())] +=
            ", " + cases.findings[k]->gain_set;
      } else {
        beaten.push_back(text);
        beaten_whose.push_back(cases.findings[k]->gain_set);
      }
    }
  }
  for (std::size_t j = 0; j < beaten.size(); ++j) {
    beaten[j] += " (the worst case of " + beaten_whose[j] + ")";
  }
  const std::string by = tolerance > 0 ? " by more than " + FormatSignificant(100 * tolerance, 2) +
                                             " %" : "";
  if (!beaten.empty()) {
    std::string line = "**Another set scores lower than " + use->name + by + " on " +
                       std::to_string(beaten_cases) + of + "**";
    if (beaten.size() < beaten_cases) {
      line += " (" + std::to_string(beaten.size()) + " distinct point" +
              (beaten.size() == 1 ? "" : "s") + ")";
    }
    line += ":";
    for (std::size_t k = 0; k < beaten.size(); ++k) line += (k ? "; " : " ") + beaten[k];
    card->push_back(line + ".");
  } else if (cases.evaluations[u].failures.empty() && cases.evaluations[u].breaks.empty()) {
    notes->push_back("Adversarial cases: " + use->name + " scores lowest (to " +
                     (tolerance > 0 ? FormatSignificant(100 * tolerance, 2) + " %" : "the bit") +
                     ") on all " + std::to_string(n) +
                     " worst cases the search found (one per gain set and scenario) and breaks no "
                     "limit there, so they do not change the choice (every set on every case: "
                     "Adversarial worst-case check).");
  }
  double low = HUGE_VAL, high = 0;
  for (const AdversaryFinding* f : cases.findings) {
    const double r = f->score / f->tuning_worst;
    if (std::isfinite(r)) {
      low = std::min(low, r);
      high = std::max(high, r);
    }
  }
  if (high > 0) {
    notes->push_back("On the case found for it, each set scores x" + Sig(low, 3) + (high > low ? "–x" + Sig(high, 3) : "") +
                     " its own worst tuning member's score: the box holds harder cases than the "
                     "tuning set samples, for every set alike; what matters is how the sets "
                     "compare there.");
  }
}

// The results card: one row per gain set, then the findings that bear on the choice between
// them (at most kCardFindings; the rest go to the notes).
constexpr std::size_t kCardFindings = 5;

void Summary(const ReportData& data, const std::string& dir, std::ostringstream& md) {
  const TuningResult& tuned = *data.tuning;
  const std::vector<ReportGainSet>& sets = data.sets;
  const std::size_t members = tuned.members.size();
  const std::vector<std::size_t> order = CardOrder(sets);
  const GainSetResult* use = sets.empty() || !sets[order.front()].result->tuned
                                 ? nullptr
                                 : sets[order.front()].result;
  md << "## Results\n\n| gain set |";
  for (std::size_t c = 0; c < tuned.output_names.size(); ++c) {
    md << " worst RMSE e_" << tuned.output_names[c] << " |";
  }
  md << " J | feasible members | held out: mean / p95 / worst | largest effort share |\n|---|";
  for (std::size_t c = 0; c < tuned.output_names.size(); ++c) md << "---|";
  md << "---|---|---|---|\n";
  for (const std::size_t g : order) {
    const GainSetResult& r = *sets[g].result;
    const std::vector<bool> feasible = FeasibleMembers(r.evaluation);
    const auto count = std::count(feasible.begin(), feasible.end(), true);
    const Statistics h = Summarise(data.held_out.evaluations[g].scenario_score);
    const std::string effort = LargestEffortShare(r, tuned);
    md << "| " << (&r == use ? "**" + r.name + "** (use)" : r.name) << " |";
    for (std::size_t c = 0; c < tuned.output_names.size(); ++c) {
      md << " " << WorstRmseText(r, c, tuned.output_units[c], members) << " |";
    }
    md << " " << ObjectiveSummary(r.evaluation, members) << " | " << count << "/"
       << feasible.size() << " | " << Sig(h.mean, 3) << " / " << Sig(h.p95, 3) << " / "
       << Sig(h.worst, 3) << (h.failures ? " (" + std::to_string(h.failures) + " failed)" : "")
       << " | " << (effort.empty() ? "no limit" : effort) << " |\n";
  }
  const bool normalised = data.problem->normalise;
  md << "\nWorst RMSE: over the " << members << " tuning-set members. J: the "
     << ToString(data.problem->objective.aggregation) << " of the members' scores"
     << (normalised ? " (1 = the published INTSMC gains on every member)" : " (RMSE in SI)")
     << ", lower is better; the robust objective adds the penalty terms (0.5 J² + penalties). "
        "Held out: the scores of "
     << data.held_out.members.size()
     << " cases never seen by the tuner, relative to the published INTSMC on the nominal case. "
        "Largest effort share: the highest value / limit of max |u|, RMS u and TV/s over the "
        "members and inputs.\n\n";
  // The findings, those that decide between the sets first: the set to use, then any set that
  // fails, breaks a limit, or is worse than a published set somewhere.
  std::vector<std::string> findings;
  if (use != nullptr) {
    std::string line = "**Use " + use->name + "**: " + GainValues(*use) +
                       " (`smctune simulate --gains " + dir + "/gains.json` runs it)";
    if (order.size() > 1) {
      const GainSetResult& second = *sets[order[1]].result;
      if (use->evaluation.ok && second.evaluation.ok) {
        // Ranked by the robust objective: a lower J may lose on its penalty terms.
        const double ratio = std::sqrt(use->evaluation.aggregate / second.evaluation.aggregate);
        line += "; J " + (ratio <= 1 ? Percent(1 - ratio) + " below " : Percent(ratio - 1) + " above ") +
                second.name + (ratio > 1 ? ", first on the robust objective with its penalty terms" : "");
      }
    }
    findings.push_back(line + ".");
  }
  for (const auto& r : data.nominal) {
    for (std::size_t g = 0; g < sets.size(); ++g) {
      if (!r.results[g].ok()) {
        findings.push_back("**" + sets[g].result->name + " fails on the nominal " +
                           r.member->scenario.name + " case: " + r.results[g].message + "**");
      }
    }
  }
  for (const auto& line : LimitFindings(tuned)) findings.push_back(line);
  std::vector<std::string> case_notes;
  AdversarialCaseLines(data, use, &findings, &case_notes);
  for (const auto& f : data.flags) findings.push_back(f);
  const std::size_t shown = std::min(findings.size(), kCardFindings);
  for (std::size_t k = 0; k < shown; ++k) md << k + 1 << ". " << findings[k] << "\n";
  if (findings.size() > shown) {
    md << "\n" << findings.size() - shown << (findings.size() - shown == 1 ? " more finding of this kind is" : " more findings of this kind are")
       << " in the notes below.\n";
  }
  md << "\n## Notes\n\n";
  // The effort limits, the adversarial worst cases, the integrator, the guard, the searches.
  md << "- Effort limits, on every member:";
  const TuningProblem& problem = *data.problem;
  const std::pair<const char*, const LimitSetting*> limits[] = {
      {"max |u|", &problem.max_abs_u},
      {"RMS u", &problem.rms_u},
      {"TV/s of u", &problem.total_variation_per_s},
      {"saturated fraction", &problem.saturated_fraction}};
  for (std::size_t k = 0; k < 4; ++k) {
    const LimitSetting& l = *limits[k].second;
    md << (k ? ";" : "") << " " << limits[k].first << " ";
    if (l.kind == LimitSetting::Kind::kPublished) {
      md << "≤ the published INTSMC gains' value on the same member";
    } else if (l.kind == LimitSetting::Kind::kNone) {
      md << "unlimited";
    } else {
      md << "≤";
      for (double v : l.values) md << " " << Sig(v);
    }
  }
  md << ". A limit counts as broken above limit + " << Percent(problem.objective.limit_tolerance)
     << " of it (saturated fraction: of 1 % of the time; `constraints.tolerance`). The objective "
     << (problem.constraints_on == ConstraintScope::kAll ? "penalises them on every member"
                                                         : "penalises them on each scenario's nominal member")
     << " (`constraints.on = " << ToString(problem.constraints_on)
     << "`); breaks are checked on every member. Per member: gains.json.\n";
  for (const auto& line : case_notes) md << "- " << line << "\n";
  if (!tuned.method_choice.empty()) {
    md << "- Integrator of every simulation of the tuning and of this report: "
       << tuned.method_choice << ".\n";
  }
  for (const auto& line : AccuracyFindings(ReportGuards(data), data.accuracy_references)) {
    md << "- " << line << "\n";
  }
  for (const auto& line : SearchFindings(tuned)) md << "- " << line << "\n";
  for (const auto& line : RunCostNotes(tuned)) md << "- " << line << "\n";
  for (const auto& line : BoundFindings(tuned, Spaces(data))) md << "- " << line << "\n";
  const auto& flags = data.flags;
  if (flags.empty()) {
    md << "- No tuned set is worse than any published gain set"
       << (data.score_tolerance > 0
               ? " by more than " + FormatSignificant(100 * data.score_tolerance, 2) +
                     " % (the accuracy bound, to which the guard confirmed the scores)"
               : std::string())
       << " on any tuning or held-out case.\n";
  }
  for (std::size_t k = shown; k < findings.size(); ++k) md << "- " << findings[k] << "\n";
}


void GainTable(const ReportData& data, std::ostringstream& md) {
  const std::vector<ReportGainSet>& sets = data.sets;
  // Gains.
  md << "\n## Gain sets\n\nFeasible: the member's run succeeds and breaks no effort limit, the "
        "command u_cmd within the input range included (members numbered #1.. as in the tuning "
        "scenario set's table).\n\n| gain set | controller | gains | robust objective | feasible members |\n"
        "|---|---|---|---|---|\n";
  for (const auto& g : sets) {
    const std::vector<bool> feasible = FeasibleMembers(g.result->evaluation);
    std::size_t count = 0;
    std::string infeasible;
    for (std::size_t s = 0; s < feasible.size(); ++s) {
      if (feasible[s]) {
        ++count;
      } else {
        infeasible += (infeasible.empty() ? "#" : ", #") + std::to_string(s + 1);
      }
    }
    md << "| " << g.result->name << " | " << g.result->controller << " | " << GainValues(*g.result)
       << " | " << Sig(g.result->evaluation.cost) << " | " << count << "/" << feasible.size()
       << (infeasible.empty() ? "" : " (**not " + infeasible + "**)") << " |\n";
  }
}

void NominalSections(const ReportData& data, std::ostringstream& md) {
  const std::vector<ReportGainSet>& sets = data.sets;
  // Nominal scenarios: RMSE per state and effort.
  for (const auto& r : data.nominal) {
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
      md << "| " << sets[g].result->name << " |";
      for (int c = 0; c < columns; ++c) {
        md << " " << (r.results[g].ok() ? Sig(r.metrics[g].error_rmse[static_cast<std::size_t>(c)]) : "failed") << " |";
      }
      md << "\n";
    }
    md << "\nEffort (chattering = total variation of the input per second):\n\n"
       << "| gain set | input | max \\|u\\| | RMS u | TV/s | saturated | u_cmd min, max "
          "(between samples too) | u_cmd beyond the range |\n"
          "|---|---|---|---|---|---|---|---|\n";
    for (std::size_t g = 0; g < sets.size(); ++g) {
      for (int j = 0; j < p.num_inputs(); ++j) {
        const auto& in = p.shape().inputs[static_cast<std::size_t>(j)];
        const auto& e = r.metrics[g].effort[static_cast<std::size_t>(j)];
        md << "| " << sets[g].result->name << " | " << in.name << " (" << in.unit << ") | ";
        if (!r.results[g].ok()) {  // the partial run's effort is not the case's
          md << "failed | failed | failed | failed | failed | failed |\n";
          continue;
        }
        md << Sig(e.max_abs) << " | " << Sig(e.rms) << " | " << Sig(e.total_variation_per_s)
           << " | " << Percent(e.saturated_fraction) << " | " << Sig(e.command_min) << ", "
           << Sig(e.command_max) << " | " << Sig(e.command_excess) << " |\n";
      }
    }
  }
}

void TuningSetTable(const ReportData& data, std::ostringstream& md) {
  const TuningProblem& problem = *data.problem;
  const TuningResult& tuned = *data.tuning;
  const std::vector<ReportGainSet>& sets = data.sets;
  // Tuning set scores.
  md << "\n## Tuning scenario set\n\nScore J_s = RMSE / published INTSMC RMSE on the same member "
        "(RMS over channels); the robust objective aggregates them ("
     << ToString(problem.objective.aggregation) << ").\n\n| member |";
  for (const auto& g : sets) md << " " << g.result->name << " |";
  md << "\n|---|";
  for (std::size_t g = 0; g < sets.size(); ++g) md << "---|";
  md << "\n";
  for (std::size_t s = 0; s < tuned.members.size(); ++s) {
    md << "| #" << s + 1 << " " << tuned.members[s].label << " |";
    for (const auto& g : sets) {
      const auto& scores = g.result->evaluation.scenario_score;
      md << " " << (s < scores.size() ? Sig(scores[s], 4) : "failed") << " |";
    }
    md << "\n";
  }
}

// Every gain set on each worst case of the last round, relative to the lowest score there.
void CaseTable(const ReportData& data, std::ostringstream& md) {
  const AdversarialCases& cases = data.adversarial;
  if (cases.empty()) return;
  const std::vector<ReportGainSet>& sets = data.sets;
  md << "\n### Every gain set on each worst case\n\nEach row is the worst case the search found "
        "for one gain set and scenario (the last round); every gain set is scored there as on the "
        "tuning set (score J_s, every effort limit applied), with its ratio to the lowest score on "
        "that case (**bold**: the lowest). A case bears on the choice where the set ranked first "
        "is not the lowest there, fails or breaks a limit (the results card says so).\n\n"
        "| case | found for |";
  for (const auto& g : sets) md << " " << g.result->name << " |";
  md << "\n|---|---|";
  for (std::size_t g = 0; g < sets.size(); ++g) md << "---|";
  md << "\n";
  for (std::size_t k = 0; k < cases.findings.size(); ++k) {
    double lowest = HUGE_VAL;
    for (const auto& e : cases.evaluations) {
      if (std::isfinite(e.scenario_score[k])) lowest = std::min(lowest, e.scenario_score[k]);
    }
    md << "| " << cases.members[k].label << " | " << cases.findings[k]->gain_set << " |";
    for (const auto& e : cases.evaluations) {
      const double s = e.scenario_score[k];
      int breaks = 0;
      for (const auto& b : e.breaks) breaks += b.member == static_cast<int>(k);
      std::string cell = !std::isfinite(s) ? std::string("failed")
                         : s == lowest      ? "**" + Sig(s) + "** (x1)"
                                            : Sig(s) + " (x" + Sig(s / lowest, 3) + ")";
      if (breaks > 0) cell += ", breaks " + std::to_string(breaks) + " limit" + (breaks > 1 ? "s" : "");
      md << " " << cell << " |";
    }
    md << "\n";
  }
}

void AdversarialSection(const ReportData& data, std::ostringstream& md) {
  const TuningResult& tuned = *data.tuning;
  if (tuned.adversarial.empty()) return;
  md << "\n## Adversarial worst-case check\n\nFor every gain set and scenario, an NLopt global "
        "maximisation (budget and seed in the effective config, `adversarial.*`) of the score plus "
        "the absolute effort-limit violations over the continuous box of every truth deviation and "
        "setting with a tuning or held-out range, started from the set's worst tuning member. "
        "Score = RMS over channels of RMSE / the normalisation of the scenario's nominal member "
        "(so it compares across the box). Flagged: the run fails, an effort limit breaks, or the "
        "score exceeds the set's worst tuning member by more than "
     << Percent(tuned.adversarial.front().tolerance) << " (`adversarial.tolerance`).\n";
  CaseTable(data, md);
  for (const auto& round : tuned.adversarial) {
    md << "\n### Round " << round.round << "\n\nEach set's worst case against its own worst tuning "
          "member (ratio: of the two scores).\n\n| gain set | scenario | worst tuning member | score "
          "| worst found | score | ratio |";
    for (std::size_t c = 0; c < tuned.output_names.size(); ++c) {
      md << " RMSE e_" << tuned.output_names[c] << " (" << tuned.output_units[c] << ") |";
    }
    md << " evaluations | flagged |\n|---|---|---|---|---|---|---|";
    for (std::size_t c = 0; c < tuned.output_names.size(); ++c) md << "---|";
    md << "---|---|\n";
    for (const auto& f : round.findings) {
      const std::string point = AdversarialPoint(*data.problem, f.scenario, f.truth, f.settings);
      md << "| " << f.gain_set << " | " << f.scenario << " | " << f.tuning_worst_member << " | "
         << Sig(f.tuning_worst) << " | " << (point.empty() ? "—" : point) << " | "
         << (f.failure.empty() ? Sig(f.score) : "failed: " + f.failure) << " | "
         << Sig(f.score / f.tuning_worst, 3) << " |";
      for (double r : f.rmse) md << " " << Sig(r) << " |";
      md << " " << f.evaluations << " | " << (f.flagged ? "**yes**" : "no") << " |\n";
    }
    if (!round.added_members.empty()) {
      md << "\nAdded to the tuning set:";
      for (std::size_t k = 0; k < round.added_members.size(); ++k) {
        md << (k ? ";" : "") << " " << round.added_members[k];
      }
      md << ". Re-tuned from the current gains (robust objective on the enlarged set, before → "
            "after):";
      for (std::size_t k = 0; k < round.retuned.size(); ++k) {
        const auto& t = round.retuned[k];
        md << (k ? ";" : "") << " " << t.gain_set << " " << Sig(t.cost_before) << " → "
           << Sig(t.cost_after) << " (" << t.evaluations << " evaluations)";
      }
      md << ".\n";
    }
  }
}

void HeldOutSection(const ReportData& data, std::ostringstream& md) {
  const TuningProblem& problem = *data.problem;
  const TuningResult& tuned = *data.tuning;
  const std::vector<ReportGainSet>& sets = data.sets;
  // Held-out.
  md << "\n## Held-out evaluation\n\n";
  md << data.held_out.members.size() << " cases (" << problem.held_out.members << " per scenario, Latin "
     << "hypercube, seed " << problem.held_out.seed << "), disjoint from the tuning set (checked "
     << "case by case). Ranges sampled:";
  for (const auto& [name, range] : problem.held_out.truth) {
    if (range.first < range.second) md << " " << name << " ∈ [" << Sig(range.first) << ", " << Sig(range.second) << "];";
  }
  for (const auto& scenario : problem.scenario_names) {
    for (const auto& [name, range] : problem.held_out.settings.at(scenario)) {
      if (range.first < range.second) {
        md << " " << scenario << "." << name << " ∈ [" << Sig(range.first) << ", " << Sig(range.second) << "];";
      }
    }
  }
  md << " everything else at the scenario's values. Score = RMS over channels of RMSE / published "
        "INTSMC RMSE on the nominal member of the same scenario (so published INTSMC scores 1 on "
        "that member). Every case and gain set: `held_out.csv`.\n";
  for (const auto& scenario : problem.scenario_names) {
    const auto index = MembersOf(data.held_out.members, scenario);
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
        scores.push_back(data.held_out.evaluations[g].scenario_score[m]);
        for (std::size_t c = 0; c < rmse.size(); ++c) rmse[c].push_back(data.held_out.evaluations[g].rmse[m][c]);
      }
      const Statistics h = Summarise(scores);
      md << "| " << sets[g].result->name << " | " << h.failures << " | " << Sig(h.mean) << " | "
         << Sig(h.p95) << " | " << Sig(h.worst) << " |";
      for (const auto& values : rmse) {
        const Statistics r = Summarise(values);
        md << " " << Sig(r.mean) << " | " << Sig(r.p95) << " | " << Sig(r.worst) << " |";
      }
      md << "\n";
    }
  }
}

void SensitivitySection(const ReportData& data, std::ostringstream& md) {
  const TuningProblem& problem = *data.problem;
  const std::vector<ReportGainSet>& sets = data.sets;
  // Sensitivity.
  md << "\n## Sensitivity at the optimum\n\nFrom the Jacobian of the residuals that the Ceres "
        "stage uses (central differences, local-stage tolerances), with the aggregate's weights "
        "frozen at the optimum. d ln J / d ln g: relative change of the robust cost per relative "
        "change of a gain (≈ 0 at an interior optimum). Singular values of dr/d ln g: how well "
        "each combination of ln g is determined.\n";
  for (const auto& g : sets) {
    const GainSetResult& r = *g.result;
    if (!r.tuned) continue;
    md << "\n### " << r.name << "\n\n";
    if (!r.sensitivity_run) {
      md << "Not computed (the run was interrupted or the residuals could not be evaluated).\n";
      continue;
    }
    const auto space = g.space;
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
       << SensitivityInterpretation(r, space, problem.objective.aggregation != Aggregation::kMean)
       << "\n";
  }
}

void ConvergenceTable(const ReportData& data, std::ostringstream& md) {
  const std::vector<ReportGainSet>& sets = data.sets;
  // Convergence.
  md << "\n## Convergence\n\n| gain set | global evaluations | global best | NLopt status | "
        "local iterations | local evaluations | local start → final | accepted | wall time (s) |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& g : sets) {
    const GainSetResult& r = *g.result;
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
  // Global stages of several runs (an exploration, restarts): each run's best, the lowest marked.
  bool first = true;
  for (const auto& g : sets) {
    const GainSetResult& r = *g.result;
    if (!r.tuned || r.global.runs.size() < 2) continue;
    if (first) md << "\n";
    first = false;
    const auto lowest = std::min_element(
        r.global.runs.begin(), r.global.runs.end(),
        [](const SearchRun& a, const SearchRun& b) { return a.cost < b.cost; });
    md << "- " << r.name << ": " << r.global.runs.size()
       << " global runs sharing the budget, each run's best cost:";
    for (auto it = r.global.runs.begin(); it != r.global.runs.end(); ++it) {
      md << (it == r.global.runs.begin() ? " " : ", ") << (it == lowest ? "**" : "")
         << Sig(it->cost, 5) << (it == lowest ? "**" : "") << " (" << it->algorithm << ", seed "
         << it->seed << ", " << it->evaluations << " evaluations)";
    }
    md << ".\n";
  }
  // The polish after the local stage (not in the local columns above): its evaluations in all
  // (over every start's end with local.polish_starts = every), the status of the polish that
  // reached its best, and the lowest local end before and after it.
  first = true;
  for (const auto& g : sets) {
    const GainSetResult& r = *g.result;
    if (!r.tuned || !r.polish.run) continue;
    if (first) md << "\n";
    first = false;
    md << "- " << r.name << ": polish by " << r.polish.algorithm << ", " << r.polish.evaluations
       << " evaluations in all (" << r.polish.status << "): the lowest local end "
       << Sig(r.polish.start_cost, 5) << " → " << Sig(r.polish.final_cost, 5)
       << (r.polish.accepted ? " (kept)"
                             : " (kept the local end: no lower point whose runs all succeed)")
       << ".\n";
  }
}

}  // namespace

std::string SeedStudyTable(const SeedStudyResult& s) {
  std::ostringstream md, flags;
  // A cost the accuracy guard flagged is marked, and its note follows the table.
  const auto cell = [&](double cost, const AccuracyCheck& a, const std::string& set,
                        const std::string& run) {
    if (!a.run) return " " + Sig(cost, 5) + " (unchecked) |";
    if (!a.flagged) return " " + Sig(cost, 5) + " |";
    flags << "- (!) " << set << ", " << run << ": the accuracy guard flagged this cost: " << a.note
          << "\n";
    return " " + Sig(cost, 5) + " (!) |";
  };
  md << "| gain set |";
  for (unsigned seed : s.seeds) md << " seed " << seed << " |";
  md << " reference | spread | best known | worst above best known |\n|---|";
  for (std::size_t i = 0; i < s.seeds.size() + 4; ++i) md << "---|";
  md << "\n";
  for (const auto& set : s.sets) {
    md << "| " << set.name << " |";
    for (std::size_t k = 0; k < set.costs.size(); ++k) {
      md << cell(set.costs[k], k < set.accuracy.size() ? set.accuracy[k] : AccuracyCheck{}, set.name,
                 "seed " + std::to_string(s.seeds[k]));
    }
    md << (set.reference_evaluations > 0
               ? cell(set.reference_cost, set.reference_accuracy, set.name, "reference")
               : std::string(" — |"))
       << " " << FormatFixed(100 * set.spread(), 2) << " % | " << Sig(set.best(), 5)
       << (set.best_confirmed() ? "" : " (unconfirmed)") << " | "
       << FormatFixed(100 * set.worst_gap(), 2) << " % |\n";
  }
  if (!flags.str().empty()) md << "\n" << flags.str();
  return md.str();
}

std::string SeedStudyBudgets(const SeedStudyResult& s) {
  const auto reference = [](long evaluations) {
    return evaluations > 0 ? ", the reference " + std::to_string(evaluations) : std::string();
  };
  const bool shared = std::all_of(s.sets.begin(), s.sets.end(), [&](const SeedStudySet& set) {
    return set.global_evaluations == s.global_evaluations &&
           set.reference_global_evaluations == s.reference_global_evaluations;
  });
  if (shared) {
    return std::to_string(s.global_evaluations) + " global evaluations" +
           reference(s.reference_global_evaluations);
  }
  std::string text;  // controllers with their own stages ([search.<controller>])
  for (const auto& set : s.sets) {
    text += (text.empty() ? "" : "; ") + set.name + " " + std::to_string(set.global_evaluations) +
            reference(set.reference_global_evaluations);
  }
  return text + " global evaluations";
}

namespace {

// DIR/seed_study.json of the same config: the tuned cost at seeds 1..N and the reference run.
void SeedStudySection(const ReportData& data, std::ostringstream& md) {
  if (!data.seed_study_note.empty()) {
    md << "\n## Dependence on the search seed\n\n" << data.seed_study_note << ".\n";
    return;
  }
  if (!data.has_seed_study) return;
  const SeedStudyResult& s = data.seed_study;
  md << "\n## Dependence on the search seed\n\nThe same config tuned at seeds";
  for (unsigned seed : s.seeds) md << " " << seed;
  const bool checked = std::all_of(s.sets.begin(), s.sets.end(),
                                   [](const SeedStudySet& set) { return set.all_checked(); });
  md << " (`smctune seed-study`, adversarial check and Pareto sweep off: they do not change the "
        "tuned gains; "
     << (checked ? "each cost checked by the accuracy guard"
                 : "the accuracy guard did not check the costs marked (unchecked)")
     << "), ";
  if (s.reference_global_evaluations > 0) {
    md << "and once at seed 1 with a larger global budget (the reference; " << SeedStudyBudgets(s)
       << "). ";
  }
  md << "Spread = max / min − 1 over the seeds; best known = the lowest cost of all these runs "
        "that the accuracy guard confirmed (where it confirmed none: the lowest of all, marked "
        "(unconfirmed)); the last column is how far the worst seed ends above it.\n\n"
     << SeedStudyTable(s);
}

// The accuracy-effort front (tune.pareto): one table per controller.
void ParetoSection(const ReportData& data, std::ostringstream& md) {
  const TuningResult& tuned = *data.tuning;
  const ParetoFront& front = tuned.pareto;
  if (front.points.empty()) return;
  const std::string measure(ToString(front.measure));
  md << "\n## Accuracy against effort (Pareto front)\n\n"
     << "An epsilon-constraint sweep (`pareto.*`): on every member and input, " << measure
     << " of u is limited to a factor times " << front.reference << "'s value on that member, "
     << "every other effort limit lifted (the command range kept), and Ceres refines the gains "
     << "from the neighbouring point (or the tuned set, whichever costs less there) at the local "
     << "stage's tolerances. Effort: the largest " << measure << " over members and inputs, "
     << "relative to the reference; score: the worst member's J. Each point is a local optimum "
     << "from its neighbour, so the front is an upper bound on the true one. A point whose effort "
     << "ends above its limit (+" << FormatSignificant(100 * data.problem->objective.limit_tolerance, 2)
     << " %) is **not within the limit**: no gains near the neighbour meet it.\n\n";
  md << "| controller | point | limit factor | effort | worst score J | worst RMSE per channel | "
        "within the limit | dominated | gains | guard (largest rel. difference) |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& p : front.points) {
    std::vector<std::string> names;
    for (const auto& g : tuned.gain_sets) {
      if (g.controller == p.controller) names = g.gain_names;
    }
    std::string gains, rmse;
    for (std::size_t i = 0; i < names.size() && i < static_cast<std::size_t>(p.gains.size()); ++i) {
      gains += (i ? ", " : "") + names[i] + " = " + Sig(p.gains[static_cast<Eigen::Index>(i)], 5);
    }
    for (std::size_t c = 0; c < p.worst_rmse.size(); ++c) {
      rmse += (c ? ", " : "") + tuned.output_names[c] + " " + Sig(p.worst_rmse[c]) + " " +
              tuned.output_units[c];
    }
    const bool published = p.gain_set.rfind("published_", 0) == 0;
    md << "| " << p.controller << " | " << (p.gain_set.empty() ? "sweep" : p.gain_set) << " | "
       << (published        ? std::string("— (no limit)")
           : p.gain_set.empty() ? Sig(p.factor)
                                : std::string("— (the tuning's limits)"))
       << " | " << Sig(p.effort) << " | "
       << (p.ok ? Sig(p.worst_score) : std::string("**failed**")) << " | " << rmse << " | "
       << (p.within_limit ? "yes" : "**no**") << " | " << (p.dominated ? "yes" : "no") << " | "
       << gains << " | "
       << (p.accuracy.compared > 0 ? FormatSignificant(p.accuracy.max_relative_difference, 2) +
                                         (p.accuracy.flagged ? " **flagged**" : "")
                                   : std::string("—"))
       << " |\n";
  }
  if (front.skipped.empty()) return;
  md << "\nNot run (`pareto.on_unreached = stop`: the branch of tighter limits ends at its first "
        "point not within its limit; a tighter one, started there, may or may not get lower):\n\n";
  for (const auto& k : front.skipped) {
    md << "- " << k.controller << ", factor " << Sig(k.factor) << ": the " << Sig(k.unreached_factor)
       << " point ended "
       << (std::isnan(k.unreached_effort) ? std::string("without a defined effort (a run failed)")
                                          : "at effort " + Sig(k.unreached_effort))
       << ".\n";
  }
}

void FigureSection(const ReportData& data, const RenderedFigures& rendered, const std::string& dir,
                   std::ostringstream& md) {
  const TuningProblem& problem = *data.problem;
  // Figures.
  md << "\n## Figures\n\nEach figure has its data beside it (`figures/NAME.csv`, decimated to at "
        "most " << kMaxFigurePoints << " points per series) and its gnuplot script "
        "(`figures/NAME.gp`). Published gains dashed, tuned gains solid; INTSMC blue, NTSMC red.\n";
  for (std::size_t k = 0; k < data.figures.size(); ++k) {
    const Figure& f = data.figures[k];
    auto paper = problem.plant->paper_figures.find(f.name);
    md << "\n### " << f.title << (paper != problem.plant->paper_figures.end() ? " (" + paper->second + ")" : "")
       << "\n\n";
    if (rendered.results[k].rendered) {
      md << "![" << f.name << "](figures/" << f.name << ".png)\n\n";
    } else {
      md << "*Figure skipped: " << rendered.results[k].message << ".*\n\n";
    }
    md << "Data: [figures/" << f.name << ".csv](figures/" << f.name << ".csv)\n";
  }
  if (!rendered.skipped.empty()) {
    md << "\n**" << rendered.skipped.size() << " figures were skipped (" << JoinNames(rendered.skipped) << ")**: "
       << (rendered.gnuplot.empty() ? "gnuplot was not found. Install it with `sudo apt-get install "
                             "gnuplot-nox` (or run the README's set-up command), then re-run "
                             "`smctune report " + dir + "`."
                           : "gnuplot failed; see the messages above.")
       << "\n";
  }
}

}  // namespace

std::string SensitivityInterpretation(const GainSetResult& g,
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

std::string ObjectiveSummary(const GainEvaluation& e, std::size_t members) {
  return e.ok ? Sig(std::sqrt(e.aggregate))
              : "fails on " + std::to_string(e.failures.size()) + " of " + std::to_string(members) +
                    " members";
}

std::string HeldOutCsv(const ReportData& data) {
  const HeldOutResult& h = data.held_out;
  const std::vector<ReportGainSet>& sets = data.sets;
  const TuningResult& tuned = *data.tuning;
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
    out << "," << g.result->name << "_score";
    for (std::size_t c = 0; c < tuned.output_names.size(); ++c) {
      out << "," << g.result->name << "_rmse_" << ColumnName({"e_" + tuned.output_names[c],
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

std::string ReportMarkdown(const ReportData& data, const RenderedFigures& rendered,
                           const std::string& dir) {
  const TuningProblem& problem = *data.problem;
  const TuningResult& tuned = *data.tuning;
  std::ostringstream md;
  const PlantEntry& plant = *problem.plant;
  md << "# smctune report — " << tuned.plant << "\n\n";
  md << plant.summary << ". Tuned by `smctune tune` ("
     << tuned.config_source << ", seed " << tuned.seed
     << (tuned.interrupted ? ", **interrupted: best gains so far**" : "") << "); this report by "
     << "`smctune report " << dir << "`. All quantities SI.\n\n";

  Summary(data, dir, md);
  GainTable(data, md);
  NominalSections(data, md);
  TuningSetTable(data, md);
  AdversarialSection(data, md);
  HeldOutSection(data, md);
  SensitivitySection(data, md);
  ConvergenceTable(data, md);
  SeedStudySection(data, md);
  ParetoSection(data, md);
  FigureSection(data, rendered, dir, md);
  return md.str();
}

RenderedFigures WriteReport(const ReportData& data, const std::string& dir,
                            const ReportProgress& progress) {
  RenderedFigures rendered;
  rendered.gnuplot = FindGnuplot();
  const int total = static_cast<int>(data.figures.size());
  for (const auto& f : data.figures) {
    if (progress) progress("figures", static_cast<int>(rendered.results.size()), total);
    rendered.results.push_back(RenderFigure(dir + "/figures", f, rendered.gnuplot));
    if (!rendered.results.back().rendered) rendered.skipped.push_back(f.name);
  }
  WriteFileAtomically(dir + "/held_out.csv", HeldOutCsv(data));
  const std::string markdown = ReportMarkdown(data, rendered, dir);
  WriteFileAtomically(dir + "/report.md", markdown);
  // report.html: the same content, self-contained, with every gain set's keys to copy.
  std::vector<HtmlCopyBlock> copy;
  for (const auto& set : data.sets) {
    const GainSetResult& g = *set.result;
    std::string text = "# [controller] keys of " + g.name + " (a run config), or:\n#   smctune simulate --gains " +
                       dir + "/gains.json:" + g.name + "\n#   smctune tune CONFIG --start-from " +
                       dir + "/gains.json:" + g.name + "\nname = " + g.controller + "\npreset = none\n";
    for (std::size_t i = 0; i < g.gain_names.size(); ++i) {
      text += g.gain_names[i] + " = " + FormatNumber(g.gains[static_cast<Eigen::Index>(i)]) + "\n";
    }
    copy.push_back({g.name + " (" + g.controller + ")", text});
  }
  WriteFileAtomically(dir + "/report.html", ReportHtml(markdown, dir, copy));
  return rendered;
}

}  // namespace smctune
