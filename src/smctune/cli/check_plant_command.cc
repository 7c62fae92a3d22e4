// `smctune check-plant FILE`: the numerical check of a plant file, printed as a table.

#include <ostream>

#include "smctune/cli/command_line.h"
#include "smctune/core/violations.h"
#include "smctune/problems/plant_check.h"

namespace smctune {
namespace {

void Print(const PlantCheckResult& r, std::ostream& out) {
  const PlantCheckOptions& o = r.options;
  out << "check-plant " << r.path << " (" << r.plant << ", n = " << r.order << "): " << o.samples
      << " random states and inputs inside the declared ranges, seed " << o.seed
      << ", tolerance " << FormatSignificant(o.tolerance, 3) << " (relative, central differences)\n\n"
      << "| check | worst mismatch | at | result |\n|---|---|---|---|\n";
  out << "| [dynamics], [chain], f, B finite; B non-singular | " << r.form_failures << " of " << o.samples
      << " samples fail | " << r.first_form_failure << " | " << (r.form_failures ? "FAIL" : "ok")
      << " |\n";
  auto row = [&](const PlantCheckRow& c) {
    out << "| " << c.name << " | " << FormatSignificant(c.worst, 3) << " | " << c.at << " | "
        << (c.ok ? "ok" : "FAIL") << " |\n";
  };
  for (const auto& c : r.chain) row(c);
  for (const auto& c : r.reference) row(c);
  out << "\n" << (r.passed ? "plant file OK" : "plant file FAILS the checks above") << "\n";
}

}  // namespace

int CheckPlantCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream&) {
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
      "tolerance", po::value<double>()->default_value(defaults.tolerance, FormatSignificant(defaults.tolerance, 3)),
      "largest relative mismatch accepted");
  po::positional_options_description positional;
  positional.add("file", 1);
  const CommandLine cl = ParseCommand("check-plant", args, options, positional);
  if (ShowHelp(cl, options, out)) return kExitOk;
  const std::string file = Positional(cl, "file", "check-plant", "FILE", options);
  PlantCheckOptions o;
  o.samples = cl.vm["samples"].as<int>();
  o.seed = cl.vm["seed"].as<unsigned>();
  o.tolerance = cl.vm["tolerance"].as<double>();
  Violations v;
  if (o.samples < 1) v.Add("--samples", o.samples, "--samples >= 1");
  v.RequirePositive("--tolerance", o.tolerance);
  v.ThrowIfAny();
  const PlantCheckResult result = CheckPlant(file, o);
  Print(result, out);
  return result.passed ? kExitOk : kExitFailure;
}

}  // namespace smctune
