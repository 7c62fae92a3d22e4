// Command line and config loading: the only unit that includes Boost.Program_options.
//
// INI syntax is parsed by Boost.PO (sections, `#` comments); the keys are then checked against
// the key table that the plant, scenario and controller declare. That check is as strict as
// PO's `allow_unregistered = false` (an unknown key is an error) but its message lists the
// valid keys of the section, and all violations are reported at once.

#include "src/cli/cli.h"

#include <boost/program_options.hpp>
#include <cerrno>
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
      violations_.AddMessage(Where(key) + ": " + m);
    }
  }
  const PlantEntry& ReadPlant() {
    const std::string plant_name = Lookup(given_, "plant.name", "");
    if (plant_name.empty()) {
      throw ConfigError(source_ + ": plant.name is missing; valid choices are: " +
                        JoinNames(PlantNames()));
    }
    try {
      return FindPlant(plant_name, "plant.name");
    } catch (const ConfigError& e) {
      throw ConfigError(Where("plant.name") + ": " + e.what());
    }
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
  table_.Add({"plant.name", plant.name, false, PlantNames()});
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

// ---- Subcommands ------------------------------------------------------------------------

const char* const kUsage =
    "usage: smctune <command> [options]\n"
    "\n"
    "commands:\n"
    "  simulate CONFIG [--set KEY=VALUE]... [--out DIR]   one closed-loop run\n"
    "  validate [--plant NAME] [--out DIR]                published gains vs the paper\n"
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
  if (!cl.vm.count("config")) {
    std::ostringstream text;
    text << "smctune simulate: CONFIG is missing\n\n" << options;
    throw ConfigError(text.str());
  }
  const std::string config = cl.vm["config"].as<std::string>();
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
      "smctune validate [--plant NAME] [--out DIR]\n\n"
      "Runs the published gains of both controllers on the paper's scenarios and prints\n"
      "paper vs reproduced RMSE; writes DIR/validate.csv and DIR/validate.md.\n\noptions");
  options.add_options()("help,h", "show this help")(
      "plant", po::value<std::string>(), ("one plant: " + JoinNames(PlantNames())).c_str())(
      "out", po::value<std::string>()->default_value("results/validate"), "output folder");
  const CommandLine cl = ParseCommand("validate", args, options, {});
  if (cl.help) {
    out << options << "\n";
    return kExitOk;
  }
  std::vector<std::string> plants = PlantNames();
  if (cl.vm.count("plant")) {
    const std::string name = cl.vm["plant"].as<std::string>();
    FindPlant(name, "--plant");
    plants = {name};
  }
  return RunValidateCommand(plants, cl.vm["out"].as<std::string>(), out, err);
}

}  // namespace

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
    if (args[0] == "list") return RunListCommand(out);
    err << "smctune: unknown command '" << args[0]
        << "'; valid commands are: simulate, validate, list, help\n";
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
