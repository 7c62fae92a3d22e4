#pragma once
// The typed config reader shared by the loaders (internal to src/smctune/config/): a table of declared
// keys with their defaults, read from an INI file plus --set overrides (or a stored effective
// config), collecting every violation with the source of the offending value.
//
// The key table is the config's schema: a loader declares the keys of its sections (defaults
// taken from the option structs' own initialisers, choices from the enum tables), checks the
// given keys against it (an unknown key is an error whose message lists the valid keys of its
// section) and reads typed values, reporting all violations at once.

#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "smctune/controllers/controller_options.h"
#include "smctune/core/config_entry.h"
#include "smctune/core/config_error.h"
#include "smctune/core/ini_file.h"
#include "smctune/core/param_spec.h"
#include "smctune/core/violations.h"
#include "smctune/model/plant_entry.h"
#include "smctune/sim/simulation_options.h"

namespace smctune {

// One config key: its default text and how to read it.
struct KeyDecl {
  std::string key;
  std::string default_text;  // "" = no default (the key is required)
  bool numeric = true;
  std::vector<std::string> choices;  // non-numeric keys with a fixed set of values
  // A key whose default is another key's value (a per-controller replacement): in the effective
  // config only when given, so that an unset one keeps following the key it defaults to.
  bool inherited = false;
  // What the key means, for `smctune list keys` and docs/config-reference.md: its SI unit ("" for
  // none, "1" dimensionless) and one line.
  std::string unit, doc;
  KeyDecl& Doc(std::string key_unit, std::string line) {
    unit = std::move(key_unit);
    doc = std::move(line);
    return *this;
  }
};

class KeyTable {
 public:
  KeyDecl& Add(KeyDecl decl) {
    keys_.push_back(std::move(decl));
    return keys_.back();
  }
  void AddParams(const std::string& section, const std::vector<ParamSpec>& specs) {
    for (const auto& s : specs) {
      if (s.is_choice()) {
        Add({section + "." + s.name, ChoiceName(s, s.default_value), false, s.choices})
            .Doc("", s.description);
      } else {
        Add({section + "." + s.name, FormatNumber(s.default_value), true, {}})
            .Doc(s.unit, s.description);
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


// "KEY=VALUE" texts of --set. Throws ConfigError for a text without a key.
TextMap ParseOverrides(const std::vector<std::string>& overrides);
// The value of `key`, or `fallback` when absent.
std::string Lookup(const TextMap& values, const std::string& key, const std::string& fallback);

// The keys of the config at `path` over those of its base: `config.base = FILE` names a config
// in the same folder whose keys this one's replace (a base may have a base of its own). Each key
// read from a base goes into `inherited` with that base's path. Throws ConfigError naming the
// file and config.base for a base that is missing, in another folder or in a cycle.
TextMap ReadConfigKeys(const std::string& path, std::map<std::string, std::string>* inherited);
// `path` relative to the working directory if it lies below it, else absolute.
std::string PortablePath(const std::string& path);

// Reads typed values of declared keys from the given texts (file, then --set), collecting every
// violation with the source of the offending value.
class KeyReader {
 public:
  virtual ~KeyReader() = default;

 protected:
  // Appended to the "unknown key" message of `key` (e.g. why a key that exists elsewhere cannot
  // be given here); "" by default.
  virtual std::string UnknownKeyHint(const std::string& /*key*/) const { return ""; }

 public:
  KeyReader(const std::string& path, const std::vector<std::string>& overrides,
            std::vector<std::string> sections)
      : source_(path.empty() ? "--set" : path), sections_(std::move(sections)) {
    if (!path.empty()) given_ = ReadConfigKeys(path, &from_base_);
    for (const auto& [key, value] : ParseOverrides(overrides)) {
      given_[key] = value;
      from_cli_.insert(key);
      from_base_.erase(key);
    }
  }
  // Every declared key but the per-controller replacements (KeyDecl::inherited), after Load,
  // with the rules `load` (the loader run on `overrides` plus one probe) reports for it.
  std::vector<KeyDescription> Describe(
      const std::vector<std::string>& overrides,
      const std::function<void(const std::vector<std::string>&)>& load) const;
  // A stored effective config (gains.json, a journal, a seed study) read from `source`, whose
  // messages name it; its plant.file absolute (ResolveStoredPaths), or relative to `source`'s
  // folder.
  KeyReader(const std::vector<ConfigEntry>& stored, std::vector<std::string> sections,
            const std::string& source)
      : source_(source), sections_(std::move(sections)) {
    for (const auto& e : stored) given_[e.key] = e.value;
  }

 protected:
  std::string Where(const std::string& key) const {
    if (from_cli_.count(key) != 0) return "--set";
    const auto base = from_base_.find(key);
    return base != from_base_.end() ? base->second : source_;
  }
  // A message of rules checked after loading (one per line, naming the keys whose values broke
  // it: "scenario.x0_position = 1.5 violates ..."), each line prefixed with the source of those
  // keys: "--set" when any key the line names was given by --set, else the config file.
  std::string Sourced(const std::string& message) const {
    std::string out, line;
    std::istringstream in(message);
    while (std::getline(in, line)) {
      std::string where = source_;
      std::istringstream words(line);
      for (std::string word; words >> word;) {
        while (!word.empty() && (word.back() == ',' || word.back() == ':' || word.back() == ')')) {
          word.pop_back();
        }
        if (from_cli_.count(word) != 0) {
          where = "--set";
        } else if (const auto base = from_base_.find(word);
                   base != from_base_.end() && where == source_) {
          where = base->second;
        }
      }
      out += (out.empty() ? "" : "\n") + where + ": " + line;
    }
    return out;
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
      violations_.AddMessage(Where(key) + ": " + key + " = " + ShownValue(text) +
                             " violates: must be a number (e.g. 0.5, 1e-6)");
      value = std::numeric_limits<double>::quiet_NaN();
      malformed_.insert(key);  // its range rules would only repeat the complaint
    }
    return value;
  }
  // A whole number in [lower, upper].
  long Whole(const std::string& key, long lower, long upper, long fallback) {
    const double v = Number(key);
    if (malformed_.count(key) != 0) return fallback;  // Number reported it
    // "nan" parses as a number but is no whole number: refused like 2.5.
    if (!(v == std::floor(v) && v >= static_cast<double>(lower) && v <= static_cast<double>(upper))) {
      violations_.AddMessage(Where(key) + ": " + key + " = " + ShownValue(Text(key)) +
                             " violates: a whole number in [" + std::to_string(lower) + ", " +
                             std::to_string(upper) + "]");
      return fallback;
    }
    return static_cast<long>(v);
  }
  // An enumerated key: its parser's value, or `fallback` for a text that is not one of the
  // declared choices (CheckKnownKeys reports it, listing the valid ones).
  template <typename Enum>
  Enum Choice(const std::string& key, Enum fallback,
              Enum (*parse)(std::string_view, const std::string&)) const {
    const KeyDecl* decl = table_.Find(key);
    SMCTUNE_CHECK(decl != nullptr);
    const std::string text = Text(key);
    for (const auto& c : decl->choices) {
      if (c == text) return parse(text, key);
    }
    return fallback;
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
  // Unknown keys (with the valid keys of their section) and invalid choices.
  void CheckKnownKeys();
  void AddSourced(const Violations& v) {
    for (const auto& m : v.messages()) {
      const std::string key = m.substr(0, m.find(' '));
      if (malformed_.count(key) == 0) violations_.AddMessage(Where(key) + ": " + m);
    }
  }
  // The plant: a built-in one by plant.name, or a plant file by plant.file (a path relative to
  // the config file's folder, or to the working directory for --set).
  const PlantEntry& ReadPlant();
  void DeclarePlant(const PlantEntry& plant);
  void DeclareSimulation(const PlantEntry& plant) {
    const SimulationOptions defaults;
    const auto recommended = [&](const std::string& key, const std::string& fallback) {
      auto it = plant.recommended.find(key);
      return it != plant.recommended.end() ? it->second : fallback;
    };
    table_.Add({"simulation.method",
                recommended("simulation.method", std::string(ToString(defaults.method))), false,
                NamesOf<IntegrationMethod>()})
        .Doc("", "the integrator; auto compares a non-stiff method with BDF (docs/accuracy.md)");
    struct Numeric {
      const char* key;
      double value;
      const char* unit;
      const char* doc;
    };
    for (const Numeric& n : {
             Numeric{"rel_tol", defaults.rel_tol, "1", "relative tolerance of the integrator"},
             Numeric{"abs_tol", defaults.abs_tol, "1",
                     "absolute tolerance, times each state's typical magnitude"},
             Numeric{"newton_coef", defaults.newton_coef, "1",
                     "BDF only: the Newton iteration's convergence coefficient"},
             Numeric{"max_step_s", defaults.max_step_s, "s",
                     "largest integrator step; 0: no limit"},
             Numeric{"max_num_steps", static_cast<double>(defaults.max_num_steps), "1",
                     "integrator steps allowed over the whole run"},
             Numeric{"stiff_switch_steps", static_cast<double>(defaults.stiff_switch_steps), "1",
                     "ERK only: an integrator call of more steps hands the rest of the run to "
                     "BDF; 0: never"},
             Numeric{"control_period_s", defaults.control_period_s, "s",
                     "zero-order hold period of the law; 0: continuous control"},
             Numeric{"output_interval_s", defaults.output_interval_s, "s",
                     "the output grid, on which RMSEs and effort are computed"},
             Numeric{"divergence_bound", defaults.divergence_bound, "1",
                     "a run ends as diverged once a state exceeds this times its typical "
                     "magnitude"}}) {
      table_.Add({std::string("simulation.") + n.key,
                  recommended(std::string("simulation.") + n.key, FormatNumber(n.value))})
          .Doc(n.unit, n.doc);
    }
  }
  SimulationOptions ReadSimulation() {
    SimulationOptions o;
    o.method = Choice("simulation.method", o.method, &ParseName<IntegrationMethod>);
    o.rel_tol = Number("simulation.rel_tol");
    o.abs_tol = Number("simulation.abs_tol");
    o.newton_coef = Number("simulation.newton_coef");
    o.max_step_s = Number("simulation.max_step_s");
    o.max_num_steps = Whole("simulation.max_num_steps", 1, 1L << 50, o.max_num_steps);
    o.stiff_switch_steps =
        Whole("simulation.stiff_switch_steps", 0, 1L << 50, o.stiff_switch_steps);
    o.control_period_s = Number("simulation.control_period_s");
    o.output_interval_s = Number("simulation.output_interval_s");
    o.divergence_bound = Number("simulation.divergence_bound");
    return o;
  }
  void DeclareControllerOptions() {
    const ControllerOptions defaults;
    table_.Add({"controller.smoothing_width", FormatNumber(defaults.smoothing_width)})
        .Doc("sliding variable's unit",
             "the width of the switching term tanh(sigma / smoothing_width)");
    table_.Add({"controller.singularity_guard", FormatNumber(defaults.singularity_guard)})
        .Doc("1", "the guard of the INTSMC's 3rd-order law; 0: the unguarded law");
    table_.Add({"controller.surface", std::string(ToString(defaults.surface)), false,
                NamesOf<IntsmcSurface>()})
        .Doc("", "the INTSMC's surface for chain order 3 (the same for order 2)");
    table_.Add({"controller.derivative_filter", FormatNumber(defaults.derivative_filter)})
        .Doc("s", "the time constant of the PID's filter on the error rate");
  }
  ControllerOptions ReadControllerOptions() {
    ControllerOptions o;
    o.smoothing_width = Number("controller.smoothing_width");
    o.singularity_guard = Number("controller.singularity_guard");
    o.surface = Choice("controller.surface", o.surface, &ParseName<IntsmcSurface>);
    o.derivative_filter = Number("controller.derivative_filter");
    AddSourced(FindViolations(o, "controller"));
    return o;
  }
  std::vector<ConfigEntry> Effective() const {
    std::vector<ConfigEntry> entries;
    for (const auto& decl : table_.keys()) {
      if (decl.inherited && given_.count(decl.key) == 0) continue;
      entries.push_back({decl.key, Text(decl.key), decl.numeric});
    }
    return entries;
  }

  std::string source_;
  std::vector<std::string> sections_;
  TextMap given_;
  std::set<std::string> from_cli_;
  std::map<std::string, std::string> from_base_;  // key -> the base config it was read from
  std::set<std::string> malformed_;
  KeyTable table_;
  Violations violations_;
};

// The keys of the config a `Loader` (a KeyReader with Load()) reads from `path` and `overrides`,
// with the rules each reports for the probe value (KeyReader::Describe).
template <typename Loader>
std::vector<KeyDescription> DescribeKeysOf(const std::string& path,
                                           const std::vector<std::string>& overrides) {
  Loader loader(path, overrides);
  loader.Load();
  return loader.Describe(overrides, [&](const std::vector<std::string>& probe) {
    Loader(path, probe).Load();
  });
}

}  // namespace smctune
