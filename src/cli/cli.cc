// Command line and config loading: the only unit that includes Boost.Program_options.
//
// INI syntax is parsed by Boost.PO (sections, `#` comments); the keys are then checked against
// the key table that the plant, scenario and controller declare. That check is as strict as
// PO's `allow_unregistered = false` (an unknown key is an error) but its message lists the
// valid keys of the section, and all violations are reported at once.

#include "src/cli/cli.h"

#include <boost/program_options.hpp>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <thread>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "src/cli/commands.h"
#include "src/cli/plant_file.h"
#include "src/cli/report.h"
#include "src/cli/tune.h"
#include "src/core/config_error.h"

namespace smctune {
namespace po = boost::program_options;
namespace {


std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r\n");
  return s.substr(begin, end - begin + 1);
}

bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && errno != ERANGE;
}

// One config key: its default text and how to read it.
struct KeyDecl {
  std::string key;
  std::string default_text;  // "" = no default (the key is required)
  bool numeric = true;
  std::vector<std::string> choices;  // non-numeric keys with a fixed set of values
};

class KeyTable {
 public:
  void Add(KeyDecl decl) { keys_.push_back(std::move(decl)); }
  void AddParams(const std::string& section, const std::vector<ParamSpec>& specs) {
    for (const auto& s : specs) {
      if (s.is_choice()) {
        Add({section + "." + s.name, ChoiceName(s, s.default_value), false, s.choices});
      } else {
        Add({section + "." + s.name, FormatNumber(s.default_value), true, {}});
      }
    }
  }
  const KeyDecl* Find(const std::string& key) const {
    for (const auto& k : keys_) {
      if (k.key == key) return &k;
    }
    return nullptr;
  }
  std::vector<std::string> KeysOfSection(const std::string& section) const {
    std::vector<std::string> names;
    for (const auto& k : keys_) {
      if (k.key.compare(0, section.size() + 1, section + ".") == 0) names.push_back(k.key);
    }
    return names;
  }
  const std::vector<KeyDecl>& keys() const { return keys_; }

 private:
  std::vector<KeyDecl> keys_;
};

using TextMap = std::map<std::string, std::string>;

// Reads `key = value` pairs of an INI file; duplicates are an error.
TextMap ReadIniFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ConfigError("cannot read config file '" + path + "': it is a folder");
  }
  std::ifstream in(path);
  if (!in) {
    throw ConfigError("cannot read config file '" + path + "': " + std::strerror(errno));
  }
  TextMap values;
  try {
    po::options_description none;
    const po::parsed_options parsed = po::parse_config_file(in, none, true);
    Violations v;
    for (const auto& option : parsed.options) {
      const std::string value = option.value.empty() ? "" : Trim(option.value.front());
      if (!values.emplace(option.string_key, value).second) {
        v.AddMessage(path + ": key " + option.string_key + " is given more than once");
      }
    }
    v.ThrowIfAny();
  } catch (const po::error& e) {
    throw ConfigError(path + ": " + e.what());
  }
  return values;
}

}  // namespace

IniText ReadIniText(const std::string& path) {
  IniText ini;
  ini.path = path;
  ini.values = ReadIniFile(path);
  // Lines of the keys, for messages only (the values come from Boost.Program_options above).
  std::ifstream in(path);
  std::string line, section;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string text = Trim(line.substr(0, line.find('#')));
    if (text.size() > 2 && text.front() == '[' && text.back() == ']') {
      section = Trim(text.substr(1, text.size() - 2));
    } else if (const auto eq = text.find('='); eq != std::string::npos) {
      const std::string key = (section.empty() ? "" : section + ".") + Trim(text.substr(0, eq));
      ini.lines.emplace(key, number);
    }
  }
  return ini;
}

namespace {

TextMap ParseOverrides(const std::vector<std::string>& overrides) {
  TextMap values;
  Violations v;
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    const std::string key = eq == std::string::npos ? "" : Trim(o.substr(0, eq));
    if (key.empty()) {
      v.AddMessage("--set " + o + ": expected KEY=VALUE, e.g. --set simulation.rel_tol=1e-8");
      continue;
    }
    values[key] = Trim(o.substr(eq + 1));
  }
  v.ThrowIfAny();
  return values;
}

std::string Lookup(const TextMap& values, const std::string& key, const std::string& fallback) {
  auto it = values.find(key);
  return it != values.end() ? it->second : fallback;
}

// `path` relative to the working directory if it lies below it, else absolute.
std::string PortablePath(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path absolute = fs::absolute(path, ec).lexically_normal();
  const fs::path relative = absolute.lexically_relative(fs::current_path(ec));
  const bool below = !relative.empty() && *relative.begin() != "..";
  return below ? relative.string() : absolute.string();
}

// Reads typed values of declared keys from the given texts (file, then --set), collecting every
// violation with the source of the offending value.
class KeyReader {
 public:
  KeyReader(const std::string& path, const std::vector<std::string>& overrides,
            std::vector<std::string> sections)
      : source_(path.empty() ? "--set" : path), sections_(std::move(sections)) {
    if (!path.empty()) given_ = ReadIniFile(path);
    for (const auto& [key, value] : ParseOverrides(overrides)) {
      given_[key] = value;
      from_cli_.insert(key);
    }
  }

 protected:
  std::string Where(const std::string& key) const {
    return from_cli_.count(key) ? "--set" : source_;
  }
  std::string Text(const std::string& key) const {
    const KeyDecl* decl = table_.Find(key);
    SMCTUNE_CHECK(decl != nullptr);
    return Lookup(given_, key, decl->default_text);
  }
  double Number(const std::string& key) {
    const std::string text = Text(key);
    double value = 0;
    if (text.empty()) {
      violations_.AddMessage(Where(key) + ": " + key + " is missing (a number is required)");
    } else if (!ParseNumber(text, &value)) {
      violations_.AddMessage(Where(key) + ": " + key + " = " + text +
                             " violates: must be a number (e.g. 0.5, 1e-6)");
      value = std::numeric_limits<double>::quiet_NaN();
      malformed_.insert(key);  // its range rules would only repeat the complaint
    }
    return value;
  }
  // A whole number in [lower, upper].
  long Whole(const std::string& key, long lower, long upper, long fallback) {
    const double v = Number(key);
    if (std::isnan(v)) return fallback;
    if (!(v == std::floor(v) && v >= static_cast<double>(lower) && v <= static_cast<double>(upper))) {
      violations_.AddMessage(Where(key) + ": " + key + " = " + Text(key) +
                             " violates: a whole number in [" + std::to_string(lower) + ", " +
                             std::to_string(upper) + "]");
      return fallback;
    }
    return static_cast<long>(v);
  }
  ParamValues Params(const std::string& section, const std::vector<ParamSpec>& specs) {
    ParamValues values;
    for (const auto& s : specs) {
      const std::string key = section + "." + s.name;
      // An invalid choice is reported by CheckKnownKeys; keep the default index here.
      values[s.name] = s.is_choice() ? std::max(0, FindChoice(s, Text(key))) : Number(key);
    }
    return values;
  }
  void CheckKnownKeys();
  void AddSourced(const Violations& v) {
    for (const auto& m : v.messages()) {
      const std::string key = m.substr(0, m.find(' '));
      if (malformed_.count(key) == 0) violations_.AddMessage(Where(key) + ": " + m);
    }
  }
  // The plant: a built-in one by plant.name, or a plant file by plant.file (a path relative to
  // the config file's folder, or to the working directory for --set).
  const PlantEntry& ReadPlant() {
    const std::string file = Lookup(given_, "plant.file", "");
    const std::string plant_name = Lookup(given_, "plant.name", "");
    if (!file.empty()) {
      std::filesystem::path p(file);
      if (p.is_relative() && !from_cli_.count("plant.file") && source_ != "--set") {
        p = std::filesystem::path(source_).parent_path() / p;
      }
      const PlantEntry* entry = nullptr;
      try {
        entry = &LoadPlantFile(p.lexically_normal().string());
      } catch (const ConfigError& e) {
        throw ConfigError(Where("plant.file") + ": plant.file = " + file + ": " + e.what());
      }
      if (!plant_name.empty() && plant_name != entry->name) {
        throw ConfigError(Where("plant.name") + ": plant.name = " + plant_name +
                          " violates: the plant file " + file + " declares plant.name = " +
                          entry->name + " (give one of plant.name and plant.file, or both equal)");
      }
      return *entry;
    }
    if (plant_name.empty()) {
      throw ConfigError(source_ + ": plant.name is missing; valid choices are: " +
                        JoinNames(PlantNames()) + " (or plant.file = PATH for a plant file)");
    }
    try {
      return FindPlant(plant_name, "plant.name");
    } catch (const ConfigError& e) {
      throw ConfigError(Where("plant.name") + ": " + e.what() + " (or plant.file = PATH)");
    }
  }
  void DeclarePlant(const PlantEntry& plant) {
    table_.Add({"plant.name", plant.name, false,
                plant.file.empty() ? PlantNames() : std::vector<std::string>{plant.name}});
    // The effective config records a plant file relative to the working directory when it lies
    // below it (results stay valid in another clone, run from its root), else absolutely.
    table_.Add({"plant.file", plant.file.empty() ? "" : PortablePath(plant.file), false});
    if (!plant.file.empty()) given_.erase("plant.file");
  }
  void DeclareSimulation(const PlantEntry& plant) {
    const SimulationOptions defaults;
    const auto recommended = [&](const std::string& key, const std::string& fallback) {
      auto it = plant.recommended.find(key);
      return it != plant.recommended.end() ? it->second : fallback;
    };
    table_.Add({"simulation.method", recommended("simulation.method", "bdf"), false,
                IntegrationMethodNames()});
    for (const auto& [key, value] :
         std::vector<std::pair<std::string, double>>{
             {"rel_tol", defaults.rel_tol},
             {"abs_tol", defaults.abs_tol},
             {"max_step_s", defaults.max_step_s},
             {"max_num_steps", static_cast<double>(defaults.max_num_steps)},
             {"control_period_s", defaults.control_period_s},
             {"output_interval_s", defaults.output_interval_s},
             {"divergence_bound", defaults.divergence_bound}}) {
      table_.Add({"simulation." + key, recommended("simulation." + key, FormatNumber(value))});
    }
  }
  SimulationOptions ReadSimulation() {
    SimulationOptions o;
    o.method = Text("simulation.method") == "adams" ? IntegrationMethod::kAdams
                                                    : IntegrationMethod::kBdf;
    o.rel_tol = Number("simulation.rel_tol");
    o.abs_tol = Number("simulation.abs_tol");
    o.max_step_s = Number("simulation.max_step_s");
    o.max_num_steps = Whole("simulation.max_num_steps", 1, 1L << 50, o.max_num_steps);
    o.control_period_s = Number("simulation.control_period_s");
    o.output_interval_s = Number("simulation.output_interval_s");
    o.divergence_bound = Number("simulation.divergence_bound");
    return o;
  }
  void DeclareControllerOptions() {
    const ControllerOptions defaults;
    table_.Add({"controller.smoothing_width", FormatNumber(defaults.smoothing_width)});
    table_.Add({"controller.singularity_guard", FormatNumber(defaults.singularity_guard)});
    table_.Add({"controller.surface", std::string(ToString(defaults.surface)), false,
                IntsmcSurfaceNames()});
  }
  ControllerOptions ReadControllerOptions() {
    ControllerOptions o;
    o.smoothing_width = Number("controller.smoothing_width");
    o.singularity_guard = Number("controller.singularity_guard");
    if (Text("controller.surface") == "nonsingular") o.surface = IntsmcSurface::kNonsingular;
    AddSourced(FindViolations(o, "controller"));
    return o;
  }
  std::vector<ConfigEntry> Effective() const {
    std::vector<ConfigEntry> entries;
    for (const auto& decl : table_.keys()) entries.push_back({decl.key, Text(decl.key), decl.numeric});
    return entries;
  }

  std::string source_;
  std::vector<std::string> sections_;
  TextMap given_;
  std::set<std::string> from_cli_;
  std::set<std::string> malformed_;
  KeyTable table_;
  Violations violations_;
};

void KeyReader::CheckKnownKeys() {
  for (const auto& [key, value] : given_) {
    if (table_.Find(key) != nullptr) continue;
    const std::string section = key.substr(0, key.find('.'));
    bool known_section = false;
    for (const auto& s : sections_) known_section = known_section || section == s;
    if (key.find('.') == std::string::npos || !known_section) {
      violations_.AddMessage(Where(key) + ": unknown key " + key + "; valid sections are: " +
                             JoinNames(sections_));
    } else {
      violations_.AddMessage(Where(key) + ": unknown key " + key + "; valid keys in [" + section +
                             "] are: " + JoinNames(table_.KeysOfSection(section)));
    }
  }
  for (const auto& decl : table_.keys()) {
    if (decl.choices.empty()) continue;
    const std::string text = Text(decl.key);
    bool valid = false;
    for (const auto& c : decl.choices) valid = valid || c == text;
    if (!valid) {
      violations_.AddMessage(Where(decl.key) + ": " + decl.key + " = " + text +
                             " violates: valid choices are: " + JoinNames(decl.choices));
    }
  }
}

// The config of `smctune simulate`.
class Loader : public KeyReader {
 public:
  Loader(const std::string& path, const std::vector<std::string>& overrides)
      : KeyReader(path, overrides, {"plant", "scenario", "controller", "simulation", "metrics"}) {}
  RunConfig Load();
};

RunConfig Loader::Load() {
  RunConfig run;
  run.source = source_ == "--set" ? "" : source_;
  // Names first: they decide which keys exist.
  run.plant = &ReadPlant();
  const std::string controller_name = Lookup(given_, "controller.name", "");
  if (controller_name.empty()) {
    throw ConfigError(source_ + ": controller.name is missing; valid choices are: " +
                      JoinNames(ControllerNames()));
  }
  const PlantEntry& plant = *run.plant;
  const ControllerEntry* controller_entry = nullptr;
  try {
    controller_entry = &FindController(controller_name, "controller.name");
  } catch (const ConfigError& e) {
    throw ConfigError(Where("controller.name") + ": " + e.what());
  }
  run.scenario_name = Lookup(given_, "scenario.name", plant.scenarios.front().name);
  const ScenarioEntry* scenario_entry = nullptr;
  try {
    scenario_entry = &plant.FindScenario(run.scenario_name, "scenario.name");
  } catch (const ConfigError& e) {
    throw ConfigError(Where("scenario.name") + ": " + e.what());
  }
  run.controller_name = controller_name;

  // The key table of this plant, scenario and controller.
  std::vector<std::string> scenario_names;
  for (const auto& s : plant.scenarios) scenario_names.push_back(s.name);
  DeclarePlant(plant);
  table_.AddParams("plant", plant.params);
  table_.Add({"scenario.name", plant.scenarios.front().name, false, scenario_names});
  table_.AddParams("scenario", plant.truth);
  table_.AddParams("scenario", scenario_entry->params);
  table_.Add({"controller.name", controller_name, false, ControllerNames()});
  std::vector<std::string> presets = {"none"};
  for (const auto& p : plant.presets) {
    if (p.controller == controller_name) presets.push_back(p.name);
  }
  const ControllerOptions default_options;
  table_.Add({"controller.preset", presets.size() > 1 ? presets[1] : "none", false, presets});
  DeclareControllerOptions();
  DeclareSimulation(plant);
  table_.Add({"metrics.window_start_s", "0"});
  table_.Add({"metrics.window_end_s", ""});  // default: the horizon, filled in below

  // The controller (its gains are keys too). Options first: they must be valid to build it.
  run.controller_options = ReadControllerOptions();
  // The tracked output's unit names K's unit; take it from a nominal instance.
  PlantPair probe;
  try {
    probe = MakePlantPair(plant, DefaultValues(plant.params), NominalValues(plant.truth));
  } catch (const ConfigError&) {
    SMCTUNE_CHECK(false);  // the table's own defaults must be valid
  }
  const std::string y_unit = probe.nominal->shape().outputs.front().unit;
  const int order = probe.nominal->chain_order();
  ControllerOptions build_options = run.controller_options;
  if (!violations_.empty()) build_options = default_options;
  try {
    run.controller = controller_entry->make(order, build_options, y_unit);
  } catch (const ConfigError& e) {
    throw ConfigError(Where("controller.name") + ": controller.name = " + controller_name +
                      " cannot control " + plant.name + ": " + e.what());
  }
  run.preset = Lookup(given_, "controller.preset", table_.Find("controller.preset")->default_text);
  const GainPreset* preset = plant.FindPreset(controller_name, run.preset);
  for (const auto& spec : run.controller->gain_specs()) {
    std::string default_text;
    if (preset != nullptr) {
      auto it = preset->gains.find(spec.name);
      if (it != preset->gains.end()) default_text = FormatNumber(it->second);
    }
    table_.Add({"controller." + spec.name, default_text});
  }

  CheckKnownKeys();
  // Values, section by section; every violation is collected.
  run.plant_params = Params("plant", plant.params);
  run.truth = Params("scenario", plant.truth);
  run.scenario_values = Params("scenario", scenario_entry->params);
  AddSourced(ValidateValues(plant.params, run.plant_params, "plant"));
  AddSourced(ValidateValues(plant.truth, run.truth, "scenario"));
  AddSourced(ValidateValues(scenario_entry->params, run.scenario_values, "scenario"));

  run.gains.resize(run.controller->num_gains());
  for (int i = 0; i < run.controller->num_gains(); ++i) {
    const auto& name = run.controller->gain_specs()[static_cast<std::size_t>(i)].name;
    const std::string key = "controller." + name;
    if (Text(key).empty()) {
      violations_.AddMessage(Where(key) + ": " + key + " is missing (controller.preset = " +
                             run.preset + " gives no value; valid presets: " +
                             JoinNames(presets) + ")");
      run.gains[i] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    run.gains[i] = Number(key);
  }
  AddSourced(run.controller->ValidateGains(run.gains, "controller"));

  run.simulation = ReadSimulation();
  Violations sim = FindViolations(run.simulation, "simulation");
  if (sim.empty() && std::isfinite(run.scenario_values["horizon_s"]) &&
      run.simulation.output_interval_s > run.scenario_values["horizon_s"]) {
    sim.Add("simulation.output_interval_s", run.simulation.output_interval_s,
            "simulation.output_interval_s <= scenario.horizon_s = " +
                FormatNumber(run.scenario_values["horizon_s"]));
  }
  AddSourced(sim);  // an invalid max_num_steps text was reported by Whole and left at its default

  const double horizon = run.scenario_values["horizon_s"];
  run.window.start_s = Number("metrics.window_start_s");
  run.window.end_s = given_.count("metrics.window_end_s") ? Number("metrics.window_end_s") : horizon;
  if (std::isfinite(horizon)) AddSourced(FindViolations(run.window, horizon, "metrics"));

  violations_.ThrowIfAny();

  // Build the plants and the scenario (rules linking several values throw ConfigError here).
  try {
    run.plants = MakePlantPair(plant, run.plant_params, run.truth);
    run.scenario = plant.make_scenario(run.scenario_name, run.scenario_values, *run.plants.truth);
  } catch (const ConfigError& e) {
    throw ConfigError(source_ + ": " + e.what());
  }

  // The effective configuration: every key with its final value.
  run.effective = Effective();
  for (auto& e : run.effective) {
    if (e.key == "metrics.window_end_s") e.value = FormatNumber(run.window.end_s);
  }
  return run;
}

// The config of `smctune tune`.
class TuneLoader : public KeyReader {
 public:
  TuneLoader(const std::string& path, const std::vector<std::string>& overrides)
      : KeyReader(path, overrides,
                  {"plant", "scenario", "uncertainty", "tune", "constraints", "controller",
                   "global", "local", "bounds", "simulation", "held_out"}) {}
  TuneConfig Load();

 private:
  std::vector<std::string> Words(const std::string& key) const {
    std::istringstream in(Text(key));
    std::vector<std::string> words;
    for (std::string w; in >> w;) words.push_back(w);
    return words;
  }
  // "lo hi" (or one number for a fixed value).
  std::pair<double, double> Range(const std::string& key, bool allow_single) {
    const auto words = Words(key);
    double lo = 0, hi = 0;
    const bool ok = (words.size() == 2 && ParseNumber(words[0], &lo) && ParseNumber(words[1], &hi)) ||
                    (allow_single && words.size() == 1 && ParseNumber(words[0], &lo) && (hi = lo, true));
    if (!ok) {
      violations_.AddMessage(Where(key) + ": " + key + " = " + Text(key) + " violates: " +
                             (allow_single ? "one number, or two (lower upper)"
                                           : "two numbers (lower upper)"));
      return {std::nan(""), std::nan("")};
    }
    if (!(lo <= hi)) {
      violations_.AddMessage(Where(key) + ": " + key + " = " + Text(key) +
                             " violates: lower <= upper");
    }
    return {lo, hi};
  }
  LimitSetting Limit(const std::string& key) {
    const std::string text = Text(key);
    if (text == "published") return {LimitSetting::Kind::kPublished, 0};
    if (text == "none") return {LimitSetting::Kind::kNone, 0};
    double v = 0;
    if (!ParseNumber(text, &v) || !(v >= 0)) {
      violations_.AddMessage(Where(key) + ": " + key + " = " + text +
                             " violates: published, none, or a number >= 0 (the input's unit)");
    }
    return {LimitSetting::Kind::kValue, v};
  }
};

TuneConfig TuneLoader::Load() {
  TuneConfig c;
  c.source = source_;
  c.plant = &ReadPlant();
  const PlantEntry& plant = *c.plant;
  std::vector<std::string> scenario_names;
  for (const auto& s : plant.scenarios) scenario_names.push_back(s.name);

  DeclarePlant(plant);
  table_.AddParams("plant", plant.params);
  table_.Add({"scenario.names", JoinNames(scenario_names), false});
  for (const auto& spec : plant.truth) {
    const bool uncertain = !std::isnan(spec.uncertainty_lower) &&
                           spec.uncertainty_lower < spec.uncertainty_upper;
    table_.Add({"uncertainty." + spec.name,
                uncertain ? FormatNumber(spec.uncertainty_lower) + " " +
                                FormatNumber(spec.uncertainty_upper)
                          : FormatNumber(spec.default_value),
                false});
  }
  table_.Add({"tune.controllers", "intsmc ntsmc", false});
  table_.Add({"tune.sampling", "corners", false, {"corners", "grid", "random"}});
  table_.Add({"tune.grid_points", "3"});
  table_.Add({"tune.random_samples", "8"});
  table_.Add({"tune.seed", "1"});
  table_.Add({"tune.aggregation", "worst", false, AggregationNames()});
  table_.Add({"tune.cvar_level", "0.8"});
  table_.Add({"tune.normalisation", "published", false, {"published", "none"}});
  table_.Add({"tune.threads", std::to_string(std::max(1u, std::thread::hardware_concurrency()))});
  table_.Add({"tune.failure_penalty", "10000"});
  table_.Add({"tune.constraint_weight", "100"});
  for (const char* key : {"max_abs_u", "rms_u", "total_variation_per_s", "saturated_fraction"}) {
    table_.Add({std::string("constraints.") + key, "published", false});
  }
  DeclareControllerOptions();
  const GlobalSearchOptions global;
  table_.Add({"global.algorithm", global.algorithm, false, GlobalAlgorithmNames()});
  table_.Add({"global.max_evaluations", std::to_string(global.max_evaluations)});
  table_.Add({"global.max_time_s", FormatNumber(global.max_time_s)});
  table_.Add({"global.xtol_rel", FormatNumber(global.xtol_rel)});
  table_.Add({"global.population", std::to_string(global.population)});
  const LocalRefineOptions local;
  table_.Add({"local.enabled", "true", false, {"true", "false"}});
  table_.Add({"local.max_iterations", std::to_string(local.max_iterations)});
  table_.Add({"local.function_tolerance", FormatNumber(local.function_tolerance)});
  table_.Add({"local.relative_step", FormatNumber(local.relative_step)});
  table_.Add({"local.rel_tol", FormatNumber(c.local_rel_tol)});
  table_.Add({"local.abs_tol", FormatNumber(c.local_abs_tol)});
  // Search ranges of every controller that can drive this plant's chain order.
  PlantPair probe = MakePlantPair(plant, DefaultValues(plant.params), NominalValues(plant.truth));
  const int order = probe.nominal->chain_order();
  const std::string y_unit = probe.nominal->shape().outputs.front().unit;
  std::map<std::string, std::unique_ptr<Controller>> laws;
  for (const auto& entry : ControllerTable()) {
    try {
      laws[std::string(entry.name)] = entry.make(order, ControllerOptions{}, y_unit);
    } catch (const ConfigError&) {
      continue;  // this law does not support the plant's order
    }
    for (const auto& g : laws[std::string(entry.name)]->gain_specs()) {
      table_.Add({"bounds." + std::string(entry.name) + "." + g.name,
                  FormatNumber(g.search_lower) + " " + FormatNumber(g.search_upper), false});
    }
  }
  DeclareSimulation(plant);
  const HeldOutConfig held_out;
  table_.Add({"held_out.members", std::to_string(held_out.members)});
  table_.Add({"held_out.seed", std::to_string(held_out.seed)});
  // A declared held-out range; else, for a truth deviation, its uncertainty range (Latin
  // hypercube points inside it, disjoint from the tuning set's corners and grid); else fixed.
  const auto held_out_text = [](const ParamSpec& spec) {
    if (!std::isnan(spec.held_out_lower)) {
      return FormatNumber(spec.held_out_lower) + " " + FormatNumber(spec.held_out_upper);
    }
    if (!std::isnan(spec.uncertainty_lower) && spec.uncertainty_lower < spec.uncertainty_upper) {
      return FormatNumber(spec.uncertainty_lower) + " " + FormatNumber(spec.uncertainty_upper);
    }
    return FormatNumber(spec.default_value);
  };
  for (const auto& spec : plant.truth) {
    table_.Add({"held_out." + spec.name, held_out_text(spec), false});
  }
  for (const auto& scenario : plant.scenarios) {
    for (const auto& spec : scenario.params) {
      table_.Add({"held_out." + scenario.name + "." + spec.name, held_out_text(spec), false});
    }
  }
  CheckKnownKeys();

  c.plant_params = Params("plant", plant.params);
  AddSourced(ValidateValues(plant.params, c.plant_params, "plant"));
  c.scenario_names = Words("scenario.names");
  if (c.scenario_names.empty()) {
    violations_.AddMessage(Where("scenario.names") + ": scenario.names is empty; valid choices are: " +
                           JoinNames(scenario_names));
  }
  for (const auto& n : c.scenario_names) {
    if (std::find(scenario_names.begin(), scenario_names.end(), n) == scenario_names.end()) {
      violations_.AddMessage(Where("scenario.names") + ": scenario.names = " + Text("scenario.names") +
                             " violates: " + n + " is not a scenario of " + plant.name +
                             "; valid choices are: " + JoinNames(scenario_names));
    }
  }
  for (const auto& spec : plant.truth) {
    const std::string key = "uncertainty." + spec.name;
    const auto range = Range(key, true);
    c.uncertainty[spec.name] = range;
    if (std::isnan(range.first)) continue;
    for (double v : {range.first, range.second}) {
      Violations one;
      one.RequireInRange(key, v, spec.lower, spec.upper, spec.lower_open, spec.upper_open);
      AddSourced(one);
    }
  }
  c.controllers = Words("tune.controllers");
  if (c.controllers.empty()) {
    violations_.AddMessage(Where("tune.controllers") + ": tune.controllers is empty; valid choices are: " +
                           JoinNames(ControllerNames()));
  }
  for (const auto& n : c.controllers) {
    if (laws.count(n) == 0) {
      std::vector<std::string> valid;
      for (const auto& [name, law] : laws) valid.push_back(name);
      violations_.AddMessage(Where("tune.controllers") + ": tune.controllers = " +
                             Text("tune.controllers") + " violates: valid choices are: " +
                             JoinNames(valid));
    }
  }
  const std::string sampling = Text("tune.sampling");
  c.sampling = sampling == "grid" ? Sampling::kGrid
               : sampling == "random" ? Sampling::kRandom : Sampling::kCorners;
  c.grid_points = static_cast<int>(Whole("tune.grid_points", 2, 100, 3));
  c.random_samples = static_cast<int>(Whole("tune.random_samples", 1, 100000, 8));
  c.seed = static_cast<unsigned>(Whole("tune.seed", 0, 4294967295L, 1));
  c.global.seed = c.seed;
  const std::string aggregation = Text("tune.aggregation");
  c.objective.aggregation = aggregation == "mean" ? Aggregation::kMean
                            : aggregation == "cvar" ? Aggregation::kCvar : Aggregation::kWorst;
  c.objective.cvar_level = Number("tune.cvar_level");
  {
    Violations v;
    v.RequireInRange("tune.cvar_level", c.objective.cvar_level, 0.0, 1.0, true, true);
    v.RequirePositive("tune.failure_penalty", c.objective.failure_penalty = Number("tune.failure_penalty"));
    v.RequirePositive("tune.constraint_weight",
                      c.objective.constraint_weight = Number("tune.constraint_weight"));
    AddSourced(v);
  }
  c.normalise = Text("tune.normalisation") == "published";
  c.objective.threads = static_cast<int>(Whole("tune.threads", 1, 1024, 1));
  c.max_abs_u = Limit("constraints.max_abs_u");
  c.rms_u = Limit("constraints.rms_u");
  c.total_variation_per_s = Limit("constraints.total_variation_per_s");
  c.saturated_fraction = Limit("constraints.saturated_fraction");
  c.controller_options = ReadControllerOptions();
  c.global.algorithm = Text("global.algorithm");
  c.global.max_evaluations = Whole("global.max_evaluations", 1, 100000000, global.max_evaluations);
  c.global.max_time_s = Number("global.max_time_s");
  c.global.xtol_rel = Number("global.xtol_rel");
  c.global.population = Whole("global.population", 0, 100000, 0);
  {
    Violations v = FindViolations(c.global, "global");
    Violations kept;  // the algorithm name was checked with the key table
    for (const auto& m : v.messages()) {
      if (m.rfind("global.algorithm", 0) != 0) kept.AddMessage(m);
    }
    AddSourced(kept);
  }
  c.local_enabled = Text("local.enabled") == "true";
  c.local.max_iterations = static_cast<int>(Whole("local.max_iterations", 1, 10000, 15));
  c.local.function_tolerance = Number("local.function_tolerance");
  c.local.relative_step = Number("local.relative_step");
  c.local_rel_tol = Number("local.rel_tol");
  c.local_abs_tol = Number("local.abs_tol");
  AddSourced(FindViolations(c.local, "local"));
  {
    Violations v;
    v.RequireInRange("local.rel_tol", c.local_rel_tol, 0.0, 1.0, true, true);
    v.RequirePositive("local.abs_tol", c.local_abs_tol);
    AddSourced(v);
  }
  for (const auto& [name, law] : laws) {
    for (const auto& g : law->gain_specs()) {
      const std::string key = "bounds." + name + "." + g.name;
      c.bounds[name][g.name] = Range(key, false);
    }
  }
  c.simulation = ReadSimulation();
  AddSourced(FindViolations(c.simulation, "simulation"));
  c.held_out.members = static_cast<int>(Whole("held_out.members", 2, 10000, held_out.members));
  c.held_out.seed = static_cast<unsigned>(Whole("held_out.seed", 0, 4294967295L, held_out.seed));
  const auto held_out_range = [&](const std::string& key, const ParamSpec& spec) {
    const auto range = Range(key, true);
    for (double v : {range.first, range.second}) {
      if (std::isnan(v)) break;
      Violations one;
      one.RequireInRange(key, v, spec.lower, spec.upper, spec.lower_open, spec.upper_open);
      AddSourced(one);
    }
    return range;
  };
  for (const auto& spec : plant.truth) {
    c.held_out.truth[spec.name] = held_out_range("held_out." + spec.name, spec);
  }
  for (const auto& scenario : plant.scenarios) {
    for (const auto& spec : scenario.params) {
      c.held_out.settings[scenario.name][spec.name] =
          held_out_range("held_out." + scenario.name + "." + spec.name, spec);
    }
  }
  violations_.ThrowIfAny();
  c.effective = Effective();
  try {
    ValidateTuneConfig(c);
  } catch (const ConfigError& e) {
    throw ConfigError(source_ + ": " + e.what());
  }
  return c;
}

// ---- Subcommands ------------------------------------------------------------------------

const char* const kUsage =
    "usage: smctune <command> [options]\n"
    "\n"
    "commands:\n"
    "  simulate CONFIG [--set KEY=VALUE]... [--out DIR]   one closed-loop run\n"
    "  validate [--plant NAME] [--out DIR]                published gains vs the paper\n"
    "  tune [CONFIG]... [--set KEY=VALUE]... [--out DIR] [--quiet]\n"
    "                                                     robust NLopt -> Ceres gain tuning\n"
    "  report DIR [--quiet]                               report of a tune run (DIR/gains.json)\n"
    "  check-plant FILE                                   verify a plant file numerically\n"
    "  list                                               plants, scenarios, controllers\n"
    "  help, --help; --version\n"
    "\n"
    "`smctune <command> --help` describes a command. All quantities are SI.\n";

struct CommandLine {
  po::variables_map vm;
  bool help = false;
};

CommandLine ParseCommand(const std::string& command, const std::vector<std::string>& args,
                         const po::options_description& options,
                         const po::positional_options_description& positional) {
  CommandLine cl;
  try {
    po::store(po::command_line_parser(args).options(options).positional(positional).run(), cl.vm);
    po::notify(cl.vm);
  } catch (const po::error& e) {
    std::ostringstream text;
    text << "smctune " << command << ": " << e.what() << "\n\n" << options;
    throw ConfigError(text.str());
  }
  cl.help = cl.vm.count("help") > 0;
  return cl;
}

// The required positional argument `key` of a command (shown as NAME in the usage error).
std::string Positional(const CommandLine& cl, const std::string& key, const std::string& command,
                       const std::string& name, const po::options_description& options) {
  if (!cl.vm.count(key)) {
    std::ostringstream text;
    text << "smctune " << command << ": " << name << " is missing\n\n" << options;
    throw ConfigError(text.str());
  }
  return cl.vm[key].as<std::string>();
}

int Simulate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune simulate CONFIG [--set KEY=VALUE]... [--out DIR]\n\n"
      "Runs one closed loop and writes DIR/trajectory.csv and DIR/summary.json.\n"
      "CONFIG is an INI file (see configs/); --set overrides any of its keys.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "config", po::value<std::string>(), "INI config file")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key, e.g. --set simulation.rel_tol=1e-8 (repeatable)")(
      "out", po::value<std::string>(), "output folder (default out/simulate/<config name>)")(
      "quiet,q", "print nothing but errors");
  po::positional_options_description positional;
  positional.add("config", 1);
  const CommandLine cl = ParseCommand("simulate", args, options, positional);
  if (cl.help) {
    out << options << "\n";
    return kExitOk;
  }
  const std::string config = Positional(cl, "config", "simulate", "CONFIG", options);
  const auto sets = cl.vm.count("set") ? cl.vm["set"].as<std::vector<std::string>>()
                                       : std::vector<std::string>{};
  std::string dir;
  if (cl.vm.count("out")) {
    dir = cl.vm["out"].as<std::string>();
  } else {
    std::string stem = config.substr(config.find_last_of('/') + 1);
    stem = stem.substr(0, stem.rfind(".ini"));
    dir = "out/simulate/" + stem;
  }
  RunConfig run = LoadRunConfig(config, sets);
  return RunSimulateCommand(run, dir, cl.vm.count("quiet") > 0, out, err);
}

int Validate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune validate [--plant NAME | --plant-file PATH] [--out DIR]\n\n"
      "Runs the published gains of both controllers on the paper's scenarios and prints\n"
      "paper vs reproduced RMSE; writes DIR/validate.csv and DIR/validate.md. With a plant\n"
      "file: its presets on its scenarios, against its [published] RMSEs.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "plant", po::value<std::string>(), ("one plant: " + JoinNames(PlantNames())).c_str())(
      "plant-file", po::value<std::string>(), "a plant file (see problems/README.md)")(
      "out", po::value<std::string>()->default_value("results/validate"), "output folder");
  const CommandLine cl = ParseCommand("validate", args, options, {});
  if (cl.help) {
    out << options << "\n";
    return kExitOk;
  }
  if (cl.vm.count("plant-file")) {
    if (cl.vm.count("plant")) throw ConfigError("smctune validate: give --plant or --plant-file, not both");
    const std::string path = cl.vm["plant-file"].as<std::string>();
    try {
      LoadPlantFile(path);
    } catch (const ConfigError& e) {
      throw ConfigError("--plant-file = " + path + ": " + e.what());
    }
    return RunValidatePlantFileCommand(path, cl.vm["out"].as<std::string>(), out, err);
  }
  std::vector<std::string> plants = PlantNames();
  if (cl.vm.count("plant")) {
    const std::string name = cl.vm["plant"].as<std::string>();
    FindPlant(name, "--plant");
    plants = {name};
  }
  return RunValidateCommand(plants, cl.vm["out"].as<std::string>(), out, err);
}

// The report of DIR/gains.json.
int ReportDirectory(const std::string& dir, bool quiet, std::ostream& out, std::ostream& err) {
  const std::string path = dir + "/gains.json";
  std::ifstream in(path);
  if (!in) throw ConfigError("smctune report: cannot read " + path + " (run `smctune tune` first)");
  std::stringstream text;
  text << in.rdbuf();
  const TuneReport report = ParseTuneReport(text.str(), path);
  const TuneConfig config = LoadReportedTuneConfig(report, path);
  return RunReportCommand(config, report, dir, quiet, out, err);
}

int Report(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune report DIR [--quiet]\n\n"
      "Writes DIR/report.md, DIR/held_out.csv and DIR/figures/ from DIR/gains.json of\n"
      "`smctune tune`: every gain set re-simulated on the nominal scenarios (figures, RMSE per\n"
      "state, effort) and on a held-out scenario set, plus convergence and sensitivity.\n"
      "Figures need gnuplot (without it the tables are still written).\n\noptions");
  options.add_options()("help,h", "show this help")("dir", po::value<std::string>(),
                                                     "folder with gains.json")(
      "quiet,q", "print nothing on success");
  po::positional_options_description positional;
  positional.add("dir", 1);
  const CommandLine cl = ParseCommand("report", args, options, positional);
  if (cl.help) {
    out << options << "\n";
    return kExitOk;
  }
  return ReportDirectory(Positional(cl, "dir", "report", "DIR", options), cl.vm.count("quiet") > 0,
                         out, err);
}

int CheckPlant(const std::vector<std::string>& args, std::ostream& out, std::ostream&) {
  po::options_description options(
      "smctune check-plant FILE [--samples N] [--seed S] [--tolerance T]\n\n"
      "Verifies a plant file numerically: at random states and inputs inside the declared\n"
      "ranges, the chain form ([chain], f + B u of [control]) against central differences of\n"
      "the truth dynamics ([dynamics], nominal truth values), f and B finite with B\n"
      "non-singular, and each scenario's reference derivatives against central differences.\n"
      "Exit 0 if every check passes, 1 if one fails, 2 if the file is invalid.\n\noptions");
  const PlantCheckOptions defaults;
  options.add_options()("help,h", "show this help")("file", po::value<std::string>(), "plant file")(
      "samples", po::value<int>()->default_value(defaults.samples), "random states")(
      "seed", po::value<unsigned>()->default_value(defaults.seed), "random seed")(
      "tolerance", po::value<double>()->default_value(defaults.tolerance),
      "largest relative mismatch accepted");
  po::positional_options_description positional;
  positional.add("file", 1);
  const CommandLine cl = ParseCommand("check-plant", args, options, positional);
  if (cl.help) {
    out << options << "\n";
    return kExitOk;
  }
  const std::string file = Positional(cl, "file", "check-plant", "FILE", options);
  PlantCheckOptions o;
  o.samples = cl.vm["samples"].as<int>();
  o.seed = cl.vm["seed"].as<unsigned>();
  o.tolerance = cl.vm["tolerance"].as<double>();
  Violations v;
  if (o.samples < 1) v.Add("--samples", o.samples, "--samples >= 1");
  v.RequirePositive("--tolerance", o.tolerance);
  v.ThrowIfAny();
  return RunCheckPlant(file, o, out) == 0 ? kExitOk : kExitFailure;
}

std::atomic<bool> g_stop_requested{false};
extern "C" void OnSigint(int) { g_stop_requested = true; }

int Tune(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  po::options_description options(
      "smctune tune [CONFIG]... [--set KEY=VALUE]... [--out DIR] [--quiet]\n\n"
      "Tunes INTSMC and NTSMC robustly (NLopt global search, then Ceres refinement) and writes\n"
      "DIR/gains.json. Without CONFIG: configs/robot_2dof.tune.ini and\n"
      "configs/hydraulic_axis.tune.ini into results/<plant>/ (run from the repository root).\n"
      "Ctrl-C stops cleanly: the best gains so far are written, marked interrupted (exit 130).\n\noptions");
  options.add_options()("help,h", "show this help")(
      "config", po::value<std::vector<std::string>>(), "tune config files")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key of every config, e.g. --set global.max_evaluations=50")(
      "out", po::value<std::string>(),
      "output folder (one config) or parent of <plant>/ folders (several); default results/")(
      "quiet,q", "no progress and no table")(
      "no-report", "skip `smctune report DIR` after each plant");
  po::positional_options_description positional;
  positional.add("config", -1);
  const CommandLine cl = ParseCommand("tune", args, options, positional);
  const bool no_report = cl.vm.count("no-report") > 0;
  if (cl.help) {
    out << options << "\n";
    return kExitOk;
  }
  std::vector<std::string> configs = cl.vm.count("config")
                                         ? cl.vm["config"].as<std::vector<std::string>>()
                                         : std::vector<std::string>{"configs/robot_2dof.tune.ini",
                                                                    "configs/hydraulic_axis.tune.ini"};
  const auto sets = cl.vm.count("set") ? cl.vm["set"].as<std::vector<std::string>>()
                                       : std::vector<std::string>{};
  // Load and validate every config before the first simulation.
  std::vector<TuneConfig> loaded;
  for (const auto& path : configs) loaded.push_back(TuneLoader(path, sets).Load());
  const bool quiet = cl.vm.count("quiet") > 0;
  g_stop_requested = false;
  auto previous = std::signal(SIGINT, OnSigint);
  int code = kExitOk;
  for (const auto& config : loaded) {
    std::string dir = "results/" + config.plant->name;
    if (cl.vm.count("out")) {
      dir = cl.vm["out"].as<std::string>();
      if (loaded.size() > 1) dir += "/" + config.plant->name;
    }
    code = RunTuneCommand(config, dir, quiet, &g_stop_requested, out, err);
    if (code != kExitOk || no_report) break;
    code = ReportDirectory(dir, quiet, out, err);
    if (code != kExitOk) break;
  }
  std::signal(SIGINT, previous);
  return code;
}

}  // namespace

TuneConfig LoadTuneConfig(const std::string& path, const std::vector<std::string>& overrides) {
  return TuneLoader(path, overrides).Load();
}

TuneConfig LoadReportedTuneConfig(const TuneReport& report, const std::string& source) {
  std::vector<std::string> overrides;
  for (const auto& e : report.effective_config) overrides.push_back(e.key + "=" + e.value);
  try {
    return TuneLoader("", overrides).Load();
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": the effective config it stores is not valid here: " + e.what());
  }
}

RunConfig LoadRunConfig(const std::string& path, const std::vector<std::string>& overrides) {
  Loader loader(path, overrides);
  return loader.Load();
}

RunConfig LoadNamedRun(const std::string& plant, const std::string& controller,
                       const std::string& scenario, std::vector<std::string> overrides) {
  overrides.insert(overrides.begin(), {"plant.name=" + plant, "controller.name=" + controller,
                                       "scenario.name=" + scenario});
  return LoadRunConfig("", overrides);
}

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  try {
    if (args.empty() || args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
      (args.empty() ? err : out) << kUsage;
      return args.empty() ? kExitUsage : kExitOk;
    }
    if (args[0] == "--version") {
      out << SmctuneVersion() << "\n";
      return kExitOk;
    }
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    if (args[0] == "simulate") return Simulate(rest, out, err);
    if (args[0] == "validate") return Validate(rest, out, err);
    if (args[0] == "tune") return Tune(rest, out, err);
    if (args[0] == "report") return Report(rest, out, err);
    if (args[0] == "check-plant") return CheckPlant(rest, out, err);
    if (args[0] == "list") return RunListCommand(out);
    err << "smctune: unknown command '" << args[0]
        << "'; valid commands are: simulate, validate, tune, report, check-plant, list, help\n";
    return kExitUsage;
  } catch (const ConfigError& e) {
    err << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    err << "smctune: error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace smctune
