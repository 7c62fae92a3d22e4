#include "smctune/problems/plant_file.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <ostream>
#include <set>
#include <sstream>

#include "smctune/core/config_error.h"
#include "smctune/core/ini_file.h"

namespace smctune {
namespace {

// The identifier rule as messages state it.
const std::string& IdentifierRule() {
  static const std::string rule = "an identifier [A-Za-z_][A-Za-z0-9_]* of at most " +
                                  std::to_string(ExpressionProgram::kMaxNameLength) + " characters";
  return rule;
}

// [A-Za-z_][A-Za-z0-9_]*, at most ExpressionProgram::kMaxNameLength characters.
bool IsIdentifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  if (s.size() > static_cast<std::size_t>(ExpressionProgram::kMaxNameLength)) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

bool ParseDouble(const std::string& text, double* v) {
  if (text == "inf" || text == "+inf") {
    *v = HUGE_VAL;
    return true;
  }
  if (text == "-inf") {
    *v = -HUGE_VAL;
    return true;
  }
  char* end = nullptr;
  *v = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size();
}

// Reads one plant file, collecting every violation before throwing.
class PlantFileParser {
 public:
  PlantFileParser(const IniText& ini, const PlantFileOptions& options)
      : ini_(ini), options_(options) {}
  std::shared_ptr<const DeclarativeModel> Parse();

 private:
  // "file:line: key" of a key (the file alone when the key is absent).
  std::string Where(const std::string& key) const {
    auto it = ini_.lines.find(key);
    return ini_.path + (it != ini_.lines.end() ? ":" + std::to_string(it->second) : "") + ": " +
           key;
  }
  bool Has(const std::string& key) const { return ini_.values.count(key) > 0; }
  std::string Text(const std::string& key) const {
    auto it = ini_.values.find(key);
    return it != ini_.values.end() ? it->second : "";
  }
  void Fail(const std::string& key, const std::string& message) {
    errors_.push_back(Where(key) + " " + message);
  }
  std::string Required(const std::string& key) {
    used_.insert(key);
    if (!Has(key) || Text(key).empty()) {
      errors_.push_back(ini_.path + ": " + key + " is missing");
      return "";
    }
    return Text(key);
  }
  std::vector<std::string> List(const std::string& key, bool required = true) {
    used_.insert(key);
    if (!Has(key)) {
      if (required) errors_.push_back(ini_.path + ": " + key + " is missing");
      return {};
    }
    return Words(Text(key));
  }
  std::vector<double> Numbers(const std::string& key, std::size_t count, double fallback,
                              bool required) {
    const auto words = List(key, required);
    if (words.empty()) return std::vector<double>(count, fallback);
    std::vector<double> v;
    for (const auto& w : words) {
      double x = 0;
      if (!ParseDouble(w, &x)) {
        Fail(key, "= " + Text(key) + " violates: numbers (inf allowed), one per name");
        return std::vector<double>(count, fallback);
      }
      v.push_back(x);
    }
    if (v.size() != count) {
      Fail(key, "= " + Text(key) + " violates: " + std::to_string(count) +
                    " numbers (one per declared name), got " + std::to_string(v.size()));
      return std::vector<double>(count, fallback);
    }
    return v;
  }
  std::vector<SignalInfo> Signals(const std::string& section) {
    const auto names = List(section + ".names");
    const auto units = List(section + ".units");
    if (names.size() != units.size()) {
      Fail(section + ".units", "= " + Text(section + ".units") + " violates: one unit per name (" +
                                   std::to_string(names.size()) + " names in " + section +
                                   ".names)");
    }
    std::vector<SignalInfo> s;
    for (std::size_t i = 0; i < names.size(); ++i) {
      s.push_back({names[i], i < units.size() ? units[i] : ""});
    }
    return s;
  }
  // "value [unit] [positive|nonnegative] [range lo hi] [nominal v] [uncertainty lo hi]
  // [held_out lo hi]".
  ParamSpec Spec(const std::string& key, const std::string& name, bool truth);
  int Line(const std::string& key) const {
    auto it = ini_.lines.find(key);
    return it != ini_.lines.end() ? it->second : 0;
  }
  // The specs of a section in the order of the file.
  std::vector<ParamSpec> Specs(const std::string& section, bool truth) {
    std::vector<std::string> keys;
    for (const auto& [key, value] : ini_.values) {
      if (key.compare(0, section.size() + 1, section + ".") == 0) keys.push_back(key);
    }
    std::stable_sort(keys.begin(), keys.end(),
                     [&](const std::string& a, const std::string& b) { return Line(a) < Line(b); });
    std::vector<ParamSpec> specs;
    for (const auto& key : keys) {
      used_.insert(key);
      specs.push_back(Spec(key, key.substr(section.size() + 1), truth));
    }
    return specs;
  }
  // Adds an expression of a context; reports syntax errors and symbols with the position.
  int Expression(ExpressionProgram* program, const std::string& key,
                 const std::vector<std::string>& allowed);
  void CheckSymbols(const std::vector<std::string>& names, const std::string& group);
  void CheckUnknownKeys();
  void CheckInitialChainForm(const DeclarativeModel& m);
  void ThrowIfAny() const {
    if (errors_.empty()) return;
    std::string text;
    for (const auto& e : errors_) text += (text.empty() ? "" : "\n") + e;
    throw ConfigError(text);
  }

  const IniText& ini_;
  PlantFileOptions options_;
  std::vector<std::string> errors_;
  std::set<std::string> used_;
  std::set<std::string> symbols_;
};

ParamSpec PlantFileParser::Spec(const std::string& key, const std::string& name, bool truth) {
  ParamSpec s;
  s.name = name;
  s.provenance = "[file] " + ini_.path;
  s.description = "declared in " + ini_.path;
  const auto words = Words(Text(key));
  auto bad = [&](const std::string& why) {
    Fail(key, "= " + Text(key) + " violates: " + why +
                  " (form: value [unit] [positive|nonnegative] [range lo hi] [nominal v] "
                  "[uncertainty lo hi] [held_out lo hi])");
  };
  if (!IsIdentifier(name)) bad("the name must be " + IdentifierRule());
  if (words.empty() || !ParseDouble(words[0], &s.default_value) ||
      !std::isfinite(s.default_value)) {
    bad("a finite value first");
    return s;
  }
  std::size_t i = 1;
  s.unit = "1";
  static const std::set<std::string> kKeywords = {"positive", "nonnegative", "range", "nominal",
                                                  "uncertainty", "held_out"};
  if (i < words.size() && kKeywords.count(words[i]) == 0) s.unit = words[i++];
  bool has_range = false;
  auto number = [&](double* v) {
    if (i >= words.size() || !ParseDouble(words[i], v)) return false;
    ++i;
    return true;
  };
  while (i < words.size()) {
    const std::string& w = words[i++];
    if (w == "positive") {
      if (s.lower <= 0) s.lower = 0, s.lower_open = true;
    } else if (w == "nonnegative") {
      if (s.lower < 0) s.lower = 0, s.lower_open = false;
    } else if (w == "range") {
      double lo = 0, hi = 0;
      if (!number(&lo) || !number(&hi) || !(lo < hi)) {
        return bad("range needs two numbers lo < hi"), s;
      }
      if (lo > s.lower || (lo == s.lower && !s.lower_open)) {
        s.lower = lo;
        s.lower_open = false;
      }
      s.upper = hi;
      has_range = true;
    } else if (w == "nominal" && truth) {
      if (!number(&s.nominal_value)) return bad("nominal needs a number"), s;
    } else if (w == "uncertainty" && truth) {
      if (!number(&s.uncertainty_lower) || !number(&s.uncertainty_upper)) {
        return bad("uncertainty needs two numbers"), s;
      }
    } else if (w == "held_out") {
      if (!number(&s.held_out_lower) || !number(&s.held_out_upper)) {
        return bad("held_out needs two numbers"), s;
      }
    } else {
      return bad("unexpected '" + w + "'" +
                 (truth ? "" : " (nominal and uncertainty are for [truth] only)")),
             s;
    }
  }
  if (truth && std::isnan(s.nominal_value)) s.nominal_value = s.default_value;
  // A dimensionless positive truth deviation at nominal 1 is a scale factor of a physical
  // quantity (a mass, a time constant): without its own `range`, it is admissible in
  // [1/kMaxScale, kMaxScale] (the built-in plants' rule), so that a scale such as 1e-300 is
  // refused with the rule instead of ending in a solver failure.
  constexpr double kMaxScale = 10;
  const bool scale_factor = truth && s.unit == "1" && s.lower == 0 && s.lower_open &&
                            s.nominal_value == 1;
  if (scale_factor && !has_range) {
    s.lower = 1 / kMaxScale;
    s.lower_open = false;
    s.upper = kMaxScale;
  }
  Violations v;
  auto check = [&](const std::string& what, double value) {
    if (std::isnan(value)) return;
    Violations one;
    one.RequireInRange(what, value, s.lower, s.upper, s.lower_open, s.upper_open);
    for (auto m : one.messages()) {
      if (scale_factor && !has_range) {
        m += " (a dimensionless positive deviation with nominal 1 is a scale factor, admissible "
             "in [" + FormatNumber(1 / kMaxScale) + ", " + FormatNumber(kMaxScale) +
             "] unless the line gives its own range lo hi)";
      }
      v.AddMessage(m);
    }
  };
  check(key, s.default_value);
  if (truth) check("nominal", s.nominal_value);
  check("uncertainty lo", s.uncertainty_lower);
  check("uncertainty hi", s.uncertainty_upper);
  check("held_out lo", s.held_out_lower);
  check("held_out hi", s.held_out_upper);
  for (const auto& m : v.messages()) errors_.push_back(Where(key) + ": " + m);
  return s;
}

int PlantFileParser::Expression(ExpressionProgram* program, const std::string& key,
                                const std::vector<std::string>& allowed) {
  used_.insert(key);
  if (!Has(key) || Text(key).empty()) {
    errors_.push_back(ini_.path + ": " + key + " is missing (an expression is required)");
    return -1;
  }
  const std::string text = Text(key);
  try {
    return program->Add(text, allowed);
  } catch (const ExpressionError& e) {
    std::ostringstream m;
    m << Where(key) << " = " << text << ": ";
    switch (e.kind) {
      case ExpressionError::Kind::kUnknownSymbol:
        m << "unknown symbol '" << e.token << "'";
        break;
      case ExpressionError::Kind::kSymbolNotAllowed:
        m << "symbol '" << e.token << "' is not available in this section";
        break;
      case ExpressionError::Kind::kSyntax:
        m << "syntax error: " << e.detail;
        break;
    }
    if (e.position >= 0) {
      m << " at position " << e.position + 1 << "\n    " << text << "\n    "
        << std::string(static_cast<std::size_t>(std::min<int>(e.position, static_cast<int>(text.size()))), ' ')
        << "^";
    }
    if (e.kind != ExpressionError::Kind::kSyntax) {
      std::vector<std::string> names = allowed.empty() ? program->variables() : allowed;
      m << "\n    declared symbols here: " << JoinNames(names);
    }
    errors_.push_back(m.str());
    return -1;
  }
}

void PlantFileParser::CheckSymbols(const std::vector<std::string>& names, const std::string& group) {
  const auto& reserved = ExpressionProgram::ReservedNames();
  for (const auto& n : names) {
    if (!IsIdentifier(n)) {
      errors_.push_back(ini_.path + ": " + group + ": '" + n +
                        "' is not " + IdentifierRule());
    } else if (n == "t" || std::find(reserved.begin(), reserved.end(), n) != reserved.end()) {
      errors_.push_back(ini_.path + ": " + group + ": '" + n +
                        "' is reserved (t, pi and the function names)");
    } else if (!symbols_.insert(n).second) {
      errors_.push_back(ini_.path + ": " + group + ": '" + n + "' is declared twice");
    }
  }
}

void PlantFileParser::CheckUnknownKeys() {
  for (const auto& [key, value] : ini_.values) {
    if (used_.count(key) != 0) continue;
    const std::string section = key.substr(0, key.find('.'));
    static const std::set<std::string> kSections = {
        "plant",      "states",  "inputs",    "outputs", "parameters", "truth",
        "definitions", "dynamics", "chain",   "control", "reference",  "initial",
        "events",     "scenario", "preset",   "simulation", "published", "limits",
        "scenario_set"};
    errors_.push_back(Where(key) + (kSections.count(section) ? " is not a key this plant declares"
                                                               : " is in an unknown section [" +
                                                                     section + "]") +
                      " (the format: docs/plant-files.md)");
  }
}

// Long (about 340 lines) on purpose for now: one pass over the file in the order a plant is
// declared (names, signals, ranges, parameters, scenarios, then each expression context), where
// every later step reads the symbol tables and slots the earlier ones built; each step is a
// commented block. Splitting it means moving those tables into members first (a follow-up).
std::shared_ptr<const DeclarativeModel> PlantFileParser::Parse() {
  auto m = std::make_shared<DeclarativeModel>();
  m->source = ini_.path;
  m->name = Required("plant.name");
  if (!m->name.empty() && !IsIdentifier(m->name)) {
    Fail("plant.name", "= " + m->name + " violates: " + IdentifierRule());
  }
  used_.insert("plant.summary");
  m->summary = Has("plant.summary") ? Text("plant.summary") : m->name + " (plant file)";
  {
    double n = 0;
    const std::string text = Required("plant.order");
    if (!text.empty() && (!ParseDouble(text, &n) || n != std::floor(n) || n < 2 || n > 6)) {
      Fail("plant.order", "= " + text + " violates: a whole number in [2, 6] (the chain order n)");
    } else {
      m->order = static_cast<int>(n);
    }
  }
  m->states = Signals("states");
  m->inputs = Signals("inputs");
  m->outputs = Signals("outputs");
  const std::size_t nx = m->states.size(), nu = m->inputs.size(), ny = m->outputs.size();
  if (nx == 0) errors_.push_back(ini_.path + ": states.names declares no state");
  if (nu == 0) errors_.push_back(ini_.path + ": inputs.names declares no input");
  if (ny != nu) {
    Fail("outputs.names", "= " + Text("outputs.names") + " violates: one tracked output per input (" +
                              std::to_string(nu) + " inputs)");
  }
  if (nu > static_cast<std::size_t>(kMaxDeclarativeChannels)) {
    Fail("inputs.names", "violates: at most " + std::to_string(kMaxDeclarativeChannels) + " inputs");
  }
  const auto scales = Numbers("states.scales", nx, 1.0, false);
  for (std::size_t i = 0; i < nx; ++i) {
    if (!(scales[i] > 0 && std::isfinite(scales[i]))) {
      Fail("states.scales", "= " + Text("states.scales") + " violates: every scale > 0 and finite");
      break;
    }
  }
  // The ranges check-plant samples (default +-scale).
  std::vector<double> lower = Numbers("states.lower", nx, 0.0, false);
  std::vector<double> upper = Numbers("states.upper", nx, 0.0, false);
  for (std::size_t i = 0; i < nx; ++i) {
    if (!Has("states.lower")) lower[i] = -scales[i];
    if (!Has("states.upper")) upper[i] = scales[i];
  }
  for (std::size_t i = 0; i < nx; ++i) {
    if (!(lower[i] < upper[i]) || !std::isfinite(lower[i]) || !std::isfinite(upper[i])) {
      Fail("states.lower", "violates: finite states.lower < states.upper for every state");
      break;
    }
  }
  const auto input_lower = Numbers("inputs.lower", nu, -HUGE_VAL, false);
  const auto input_upper = Numbers("inputs.upper", nu, HUGE_VAL, false);
  for (std::size_t j = 0; j < nu; ++j) {
    if (!(input_lower[j] < input_upper[j])) {
      Fail("inputs.lower", "violates: inputs.lower < inputs.upper for every input");
      break;
    }
  }
  auto to_vector = [](const std::vector<double>& v) {
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  };
  // [limits]: the failure region, "lower upper [unit]" per state (inf allowed; a state without
  // a key has none). A run fails when a state leaves it.
  std::vector<double> limit_lower(nx, -HUGE_VAL), limit_upper(nx, HUGE_VAL);
  for (std::size_t i = 0; i < nx; ++i) {
    const std::string key = "limits." + m->states[i].name;
    if (!Has(key)) continue;
    const auto words = List(key, false);
    double lo = 0, hi = 0;
    const bool unit_ok = words.size() == 2 || (words.size() == 3 && words[2] == m->states[i].unit);
    if (!unit_ok || !ParseDouble(words[0], &lo) || !ParseDouble(words[1], &hi) || !(lo < hi)) {
      Fail(key, "= " + Text(key) + " violates: two numbers lower < upper in the state's unit (" +
                    m->states[i].unit + "; inf allowed, the unit may follow)");
      continue;
    }
    limit_lower[i] = lo;
    limit_upper[i] = hi;
  }
  m->state_scales = to_vector(scales);
  m->state_lower = to_vector(lower);
  m->state_upper = to_vector(upper);
  m->state_limit_lower = to_vector(limit_lower);
  m->state_limit_upper = to_vector(limit_upper);
  m->input_lower = to_vector(input_lower);
  m->input_upper = to_vector(input_upper);

  m->params = Specs("parameters", false);
  m->truth = Specs("truth", true);
  m->definition_names = List("definitions.names", false);

  // Scenarios: [scenario.NAME] sections, each with the same settings and horizon_s.
  std::map<std::string, std::vector<std::string>> scenario_keys;
  for (const auto& [key, value] : ini_.values) {
    if (key.rfind("scenario.", 0) != 0) continue;
    const auto dot = key.find('.', 9);
    if (dot == std::string::npos) continue;
    scenario_keys[key.substr(9, dot - 9)].push_back(key.substr(dot + 1));
  }
  std::vector<std::string> scenario_order;
  for (const auto& [name, keys] : scenario_keys) scenario_order.push_back(name);
  std::stable_sort(scenario_order.begin(), scenario_order.end(),
                   [&](const std::string& a, const std::string& b) {
                     return Line("scenario." + a + "." + scenario_keys[a].front()) <
                            Line("scenario." + b + "." + scenario_keys[b].front());
                   });
  for (const auto& name : scenario_order) {
    ScenarioEntry e;
    e.name = name;
    e.summary = "scenario of " + ini_.path;
    e.params = Specs("scenario." + name, false);
    m->scenarios.push_back(std::move(e));
  }
  if (m->scenarios.empty()) {
    errors_.push_back(ini_.path + ": no scenario: declare at least one [scenario.NAME] section "
                      "with horizon_s and the settings the reference and initial state use");
  } else {
    for (const auto& s : m->scenarios[0].params) {
      if (s.name != "horizon_s") m->setting_names.push_back(s.name);
    }
    for (const auto& e : m->scenarios) {
      std::vector<std::string> names;
      for (const auto& s : e.params) {
        if (s.name != "horizon_s") names.push_back(s.name);
      }
      if (names != m->setting_names) {
        errors_.push_back(ini_.path + ": [scenario." + e.name + "] declares " + JoinNames(names) +
                          " but [scenario." + m->scenarios[0].name + "] declares " +
                          JoinNames(m->setting_names) + ": every scenario declares the same settings");
      }
      const auto h = std::find_if(e.params.begin(), e.params.end(),
                                  [](const ParamSpec& s) { return s.name == "horizon_s"; });
      if (h == e.params.end()) {
        errors_.push_back(ini_.path + ": [scenario." + e.name + "] has no horizon_s (s)");
      } else if (!(h->default_value > 0)) {
        Fail("scenario." + e.name + ".horizon_s", "violates: horizon_s > 0");
      }
    }
  }
  // Presets: [preset.CONTROLLER] gain = value (the "paper" preset of the plant table).
  std::map<std::string, GainPreset> presets;
  for (const auto& [key, value] : ini_.values) {
    if (key.rfind("preset.", 0) != 0) continue;
    const auto dot = key.find('.', 7);
    if (dot == std::string::npos) continue;
    used_.insert(key);
    GainPreset& p = presets[key.substr(7, dot - 7)];
    p.controller = key.substr(7, dot - 7);
    p.name = "paper";
    p.source = "[preset." + p.controller + "] of " + ini_.path;
    double g = 0;
    if (!ParseDouble(value, &g)) Fail(key, "= " + value + " violates: a number");
    p.gains[key.substr(dot + 1)] = g;
  }
  for (auto& [name, p] : presets) m->presets.push_back(std::move(p));
  // [published] CONTROLLER.SCENARIO.SIGNAL = RMSE over the horizon with the preset gains.
  for (const auto& [key, value] : ini_.values) {
    if (key.rfind("published.", 0) != 0) continue;
    used_.insert(key);
    std::vector<std::string> parts;
    std::stringstream in(key.substr(10));
    for (std::string part; std::getline(in, part, '.');) parts.push_back(part);
    double v = 0;
    if (parts.size() != 3 || presets.count(parts[0]) == 0 ||
        scenario_keys.count(parts[1]) == 0 || !ParseDouble(value, &v) || !(v >= 0)) {
      Fail(key, "= " + value + " violates: published.CONTROLLER.SCENARIO.SIGNAL = RMSE >= 0, "
                "with a [preset.CONTROLLER] and a [scenario.SCENARIO]");
      continue;
    }
    m->published.push_back({parts[0], parts[1], parts[2], v});
  }
  for (const auto& [key, value] : ini_.values) {
    if (key.rfind("simulation.", 0) == 0) {
      used_.insert(key);
      m->recommended[key] = value;
    }
  }
  // [scenario_set]: the plant's own scenario list, the default of a tune config's (tune.sampling
  // = list); members = labels, one "NAME=VALUE ..." key of truth deviations per label.
  if (Has("scenario_set.members")) {
    const auto labels = List("scenario_set.members");
    m->recommended["tune.sampling"] = "list";
    m->recommended["scenario_set.members"] = Text("scenario_set.members");
    for (const auto& label : labels) {
      const std::string key = "scenario_set." + label;
      used_.insert(key);
      if (!Has(key)) {
        errors_.push_back(ini_.path + ": " + key + " is missing (scenario_set.members lists " +
                          label + ")");
        continue;
      }
      for (const auto& word : Words(Text(key))) {
        const auto eq = word.find('=');
        double v = 0;
        const std::string name = eq == std::string::npos ? word : word.substr(0, eq);
        const bool known = std::any_of(m->truth.begin(), m->truth.end(),
                                       [&](const ParamSpec& t) { return t.name == name; });
        if (eq == std::string::npos || !ParseDouble(word.substr(eq + 1), &v) || !known) {
          Fail(key, "= " + Text(key) + " violates: NAME=VALUE pairs of [truth] deviations; \"" +
                        word + "\" is not one");
        }
      }
      m->recommended[key] = Text(key);
    }
  }

  // Symbols: unique, not reserved.
  std::vector<std::string> state_names, input_names, output_names, param_names, truth_names;
  for (const auto& s : m->states) state_names.push_back(s.name);
  for (const auto& s : m->inputs) input_names.push_back(s.name);
  for (const auto& s : m->outputs) output_names.push_back(s.name);
  for (const auto& s : m->params) param_names.push_back(s.name);
  for (const auto& s : m->truth) truth_names.push_back(s.name);
  CheckSymbols(state_names, "states.names");
  CheckSymbols(input_names, "inputs.names");
  CheckSymbols(param_names, "[parameters]");
  CheckSymbols(truth_names, "[truth]");
  CheckSymbols(m->definition_names, "definitions.names");
  CheckSymbols(m->setting_names, "[scenario.*] settings");
  std::vector<std::string> sign_names, chain_names;
  for (const auto& u : input_names) sign_names.push_back(u + "_sign");
  for (const auto& y : output_names) {
    for (int k = 0; k < m->order; ++k) chain_names.push_back("d" + std::to_string(k) + "_" + y);
  }
  CheckSymbols(sign_names, "input signs (<input>_sign)");
  CheckSymbols(chain_names, "measured chain (d<k>_<output>)");
  ThrowIfAny();  // the expressions below need consistent declarations

  // Plant program.
  std::vector<std::string> vars = {"t"};
  auto append = [&](const std::vector<std::string>& names, int* slot) {
    *slot = static_cast<int>(vars.size());
    vars.insert(vars.end(), names.begin(), names.end());
  };
  append(state_names, &m->state_slot);
  append(input_names, &m->input_slot);
  append(sign_names, &m->sign_slot);
  append(chain_names, &m->chain_slot);
  append(param_names, &m->param_slot);
  append(truth_names, &m->truth_slot);
  append(m->definition_names, &m->definition_slot);
  m->plant = std::make_unique<ExpressionProgram>(vars);
  auto join = [](std::initializer_list<const std::vector<std::string>*> groups) {
    std::vector<std::string> all = {"t"};
    for (const auto* g : groups) all.insert(all.end(), g->begin(), g->end());
    return all;
  };
  const std::vector<std::string> none;
  for (std::size_t d = 0; d < m->definition_names.size(); ++d) {
    // A definition may use the earlier ones and every plant symbol.
    std::vector<std::string> earlier(m->definition_names.begin(),
                                     m->definition_names.begin() + static_cast<long>(d));
    auto allowed = join({&state_names, &input_names, &sign_names, &chain_names, &param_names,
                         &truth_names, &earlier});
    m->definitions.push_back(
        Expression(m->plant.get(), "definitions." + m->definition_names[d], allowed));
  }
  const auto dynamics_symbols =
      join({&state_names, &input_names, &sign_names, &param_names, &truth_names,
            &m->definition_names});
  for (const auto& x : state_names) {
    m->dynamics.push_back(Expression(m->plant.get(), "dynamics." + x, dynamics_symbols));
  }
  const auto chain_symbols = join({&state_names, &param_names, &truth_names, &m->definition_names});
  for (const auto& y : output_names) {
    for (int k = 0; k < m->order; ++k) {
      m->chain.push_back(
          Expression(m->plant.get(), "chain." + y + "." + std::to_string(k), chain_symbols));
    }
  }
  const auto control_symbols = join({&state_names, &chain_names, &sign_names, &param_names,
                                     &truth_names, &m->definition_names});
  for (const auto& y : output_names) {
    m->f.push_back(Expression(m->plant.get(), "control.f." + y, control_symbols));
    for (const auto& u : input_names) {
      m->b.push_back(Expression(m->plant.get(), "control.b." + y + "." + u, control_symbols));
    }
  }
  // The definitions each context needs: the closure of the definitions its expressions use.
  {
    const int d0 = m->definition_slot;
    const auto nd = static_cast<int>(m->definitions.size());
    const bool complete = std::find(m->definitions.begin(), m->definitions.end(), -1) ==
                          m->definitions.end();
    auto closure = [&](const std::vector<int>& expressions) {
      std::vector<bool> needed(static_cast<std::size_t>(nd), false);
      auto mark = [&](int expression) {
        if (expression < 0) return;
        for (int v : m->plant->UsedVariables(expression)) {
          if (v >= d0 && v < d0 + nd) needed[static_cast<std::size_t>(v - d0)] = true;
        }
      };
      for (int e : expressions) mark(e);
      for (int d = nd - 1; d >= 0; --d) {  // a definition uses only earlier ones
        if (needed[static_cast<std::size_t>(d)] && complete) mark(m->definitions[static_cast<std::size_t>(d)]);
      }
      std::vector<int> list;
      for (int d = 0; d < nd; ++d) {
        if (needed[static_cast<std::size_t>(d)]) list.push_back(d);
      }
      return list;
    };
    std::vector<bool> uses_sign(static_cast<std::size_t>(nd), false);
    for (int d = 0; complete && d < nd; ++d) {
      for (int v : m->plant->UsedVariables(m->definitions[static_cast<std::size_t>(d)])) {
        const bool sign = v >= m->sign_slot && v < m->sign_slot + static_cast<int>(nu);
        const bool via = v >= d0 && v < d0 + nd && uses_sign[static_cast<std::size_t>(v - d0)];
        if (sign || via) uses_sign[static_cast<std::size_t>(d)] = true;
      }
    }
    m->dynamics_definitions = closure(m->dynamics);
    m->chain_definitions = closure(m->chain);
    m->f_definitions = closure(m->f);
    for (int d : closure(m->b)) {
      const bool in_f = std::find(m->f_definitions.begin(), m->f_definitions.end(), d) !=
                        m->f_definitions.end();
      if (!in_f || uses_sign[static_cast<std::size_t>(d)]) m->b_definitions.push_back(d);
    }
  }
  const auto event_symbols = join({&param_names, &truth_names});
  if (Has("events.times")) {
    used_.insert("events.times");
    std::stringstream times(Text("events.times"));
    int k = 0;
    for (std::string item; std::getline(times, item, ';'); ++k) {
      const std::string key = "events.times";
      try {
        m->events.push_back(m->plant->Add(Trim(item), event_symbols));
      } catch (const ExpressionError& e) {
        Fail(key, "= " + Text(key) + ": time " + std::to_string(k + 1) + " (" + Trim(item) +
                      "): " + (e.kind == ExpressionError::Kind::kSyntax
                                   ? "syntax error: " + e.detail
                                   : "symbol '" + e.token + "' is not a parameter or truth value"));
      }
    }
  }
  if (Has("events.active")) {
    m->events_active = Expression(m->plant.get(), "events.active", event_symbols);
  }

  // Scenario program: t, parameters, truth, settings.
  std::vector<std::string> svars = {"t"};
  m->s_t_slot = 0;
  m->s_param_slot = 1;
  svars.insert(svars.end(), param_names.begin(), param_names.end());
  m->s_truth_slot = static_cast<int>(svars.size());
  svars.insert(svars.end(), truth_names.begin(), truth_names.end());
  m->s_setting_slot = static_cast<int>(svars.size());
  svars.insert(svars.end(), m->setting_names.begin(), m->setting_names.end());
  m->scenario = std::make_unique<ExpressionProgram>(svars);
  for (const auto& y : output_names) {
    for (int k = 0; k <= m->order; ++k) {
      m->reference.push_back(
          Expression(m->scenario.get(), "reference." + y + "." + std::to_string(k), svars));
    }
  }
  std::vector<std::string> initial_symbols(svars.begin() + 1, svars.end());
  for (const auto& x : state_names) {
    m->initial.push_back(Expression(m->scenario.get(), "initial." + x, initial_symbols));
  }
  // Keys of a chain or reference beyond the order: a mismatch between n and the declared chain.
  for (const auto& [key, value] : ini_.values) {
    for (const char* section : {"chain.", "reference."}) {
      if (key.rfind(section, 0) != 0 || used_.count(key)) continue;
      const auto dot = key.rfind('.');
      const std::string output = key.substr(std::string(section).size(),
                                            dot - std::string(section).size());
      const std::string k = key.substr(dot + 1);
      if (std::find(output_names.begin(), output_names.end(), output) != output_names.end() &&
          std::all_of(k.begin(), k.end(), ::isdigit) && !k.empty()) {
        Fail(key, "does not match plant.order = " + std::to_string(m->order) + ": [" +
                      std::string(section).substr(0, std::string(section).size() - 1) +
                      "] holds k = 0.." +
                      std::to_string(std::string(section) == "chain." ? m->order - 1 : m->order) +
                      " for each output");
        used_.insert(key);
      }
    }
  }
  CheckUnknownKeys();
  ThrowIfAny();
  CheckInitialChainForm(*m);
  ThrowIfAny();
  if (options_.code == PlantCode::kNative) {
    std::string why;
    if (!m->plant->CompileNative(options_.native, &why) ||
        !m->scenario->CompileNative(options_.native, &why)) {
      m->native_note = why;
    }
  }
  return m;
}

// f and B at each scenario's initial state (nominal plant): finite, and B non-singular.
void PlantFileParser::CheckInitialChainForm(const DeclarativeModel& model) {
  auto shared = std::shared_ptr<const DeclarativeModel>(&model, [](const DeclarativeModel*) {});
  const PlantEntry entry = MakeDeclarativeEntry(shared);
  const ParamValues params = DefaultValues(model.params);
  const ParamValues nominal_truth = NominalValues(model.truth);
  for (const auto& scenario : model.scenarios) {
    const std::string where = ini_.path + ": scenario " + scenario.name + ": at the initial state";
    try {
      const auto nominal = entry.make_plant(params, nominal_truth);
      const auto truth = entry.make_plant(params, DefaultValues(model.truth));
      const Scenario s = entry.make_scenario(scenario.name, DefaultValues(scenario.params), *truth);
      const auto& plant = dynamic_cast<const DeclarativePlant&>(*nominal);
      Eigen::VectorXd chain(static_cast<Eigen::Index>(model.outputs.size()) * model.order);
      plant.CalcChainState(0.0, s.x0, chain);
      if (!chain.allFinite()) {
        errors_.push_back(where + " the measured chain [chain] is not finite");
        continue;
      }
      for (double sign : {1.0, -1.0}) {
        const std::vector<double> signs(model.inputs.size(), sign);
        Eigen::VectorXd f;
        Eigen::MatrixXd b;
        const bool finite = plant.CalcChainForm(0.0, s.x0, chain, signs.data(), &f, &b);
        std::ostringstream values;
        values << "f = [" << f.transpose() << "], B = [" << b << "]";
        if (!finite) {
          errors_.push_back(where + " (input signs " + FormatNumber(sign) +
                            ") [control] f or B is not finite: " + values.str());
        } else if (!(std::abs(b.determinant()) > 0.0)) {
          errors_.push_back(where + " (input signs " + FormatNumber(sign) +
                            ") [control] B is singular (b = 0): " + values.str() +
                            "; the input cannot act on y^(n) there");
        }
      }
    } catch (const ConfigError& e) {
      errors_.push_back(e.what());
    }
  }
}

}  // namespace

std::shared_ptr<const DeclarativeModel> ParsePlantFile(const IniText& ini,
                                                       const PlantFileOptions& options) {
  return PlantFileParser(ini, options).Parse();
}

const PlantEntry& LoadPlantFile(const std::string& path, PlantCode code) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, PlantCode>, std::unique_ptr<PlantEntry>> loaded;
  std::error_code ec;
  const auto key = std::make_pair(std::filesystem::weakly_canonical(path, ec).string(), code);
  std::lock_guard<std::mutex> lock(mutex);
  auto it = loaded.find(key);
  if (it != loaded.end()) return *it->second;
  PlantFileOptions options;
  options.code = code;
  const auto model = ParsePlantFile(ReadIniText(path), options);
  if (!model->native_note.empty()) {
    std::cerr << "smctune: warning: plant.code = native for " << path << ": "
              << model->native_note << "; its expressions are interpreted (muparser)\n";
  }
  auto entry = std::make_unique<PlantEntry>(MakeDeclarativeEntry(model));
  return *loaded.emplace(key, std::move(entry)).first->second;
}

}  // namespace smctune
