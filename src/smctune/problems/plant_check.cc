#include "smctune/problems/plant_check.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "smctune/core/uniform.h"
#include "smctune/problems/declarative_plant.h"
#include "smctune/problems/plant_file.h"

namespace smctune {
namespace {

// Worst relative mismatch of a check: |a - b| / (|b| + RMS of b over the samples), so that
// quantities passing through zero are not judged by their smallest values.
struct Check {
  std::string name;
  std::vector<double> computed, expected;
  std::vector<std::string> where;
  int failures = 0;  // non-finite or singular cases
  double Worst(std::string* at) const {
    double rms = 0;
    for (double e : expected) rms += e * e;
    rms = std::sqrt(rms / std::max<std::size_t>(1, expected.size()));
    double worst = 0;
    for (std::size_t k = 0; k < expected.size(); ++k) {
      const double r = std::abs(computed[k] - expected[k]) / (std::abs(expected[k]) + rms + 1e-300);
      if (!(r <= worst)) {
        worst = r;
        *at = where[k];
      }
    }
    return worst;
  }
};

std::string StateText(const Eigen::VectorXd& x, double t) {
  std::ostringstream s;
  s << "t = " << FormatSignificant(t, 4) << ", x = [";
  for (Eigen::Index i = 0; i < x.size(); ++i) s << (i ? ", " : "") << FormatSignificant(x[i], 4);
  return s.str() + "]";
}

// The chain form at random states: d/dt y^(k) against y^(k+1) (and f + B u for k = n - 1) by
// central differences along the flow; `form` collects the samples where it is not defined.
std::vector<Check> ChainChecks(const DeclarativePlant& plant, const PlantCheckOptions& o,
                               std::mt19937_64& rng, Check* form_out) {
  const DeclarativeModel& m = plant.model();
  const int n = m.order;
  const auto nx = static_cast<Eigen::Index>(m.states.size());
  const auto channels = static_cast<Eigen::Index>(m.outputs.size());
  const double horizon = Get(DefaultValues(m.scenarios.front().params), "horizon_s");
  Check& form = *form_out;
  std::vector<Check> chain_checks(static_cast<std::size_t>(channels * n));
  for (Eigen::Index i = 0; i < channels; ++i) {
    for (int k = 0; k < n; ++k) {
      chain_checks[static_cast<std::size_t>(i * n + k)].name =
          "d/dt " + m.outputs[static_cast<std::size_t>(i)].name + "^(" + std::to_string(k) + ") = " +
          (k + 1 < n ? m.outputs[static_cast<std::size_t>(i)].name + "^(" + std::to_string(k + 1) + ") [chain]"
                     : std::string("f + B u [control]"));
    }
  }
  form.name = "[dynamics], [chain], f, B finite and B non-singular";
  Eigen::VectorXd x(nx), xdot(nx), u(channels), chain(channels * n), plus(channels * n),
      minus(channels * n), f;
  Eigen::MatrixXd b;
  for (int s = 0; s < o.samples; ++s) {
    for (Eigen::Index i = 0; i < nx; ++i) {
      x[i] = m.state_lower[i] + (m.state_upper[i] - m.state_lower[i]) * Uniform(rng);
    }
    for (Eigen::Index j = 0; j < channels; ++j) {
      const double lo = std::isfinite(m.input_lower[j]) ? m.input_lower[j] : -1.0;
      const double hi = std::isfinite(m.input_upper[j]) ? m.input_upper[j] : 1.0;
      u[j] = lo + (hi - lo) * Uniform(rng);
    }
    const double t = horizon * Uniform(rng);
    const std::string where = StateText(x, t);
    plant.CalcDerivatives(t, x, u, xdot);
    plant.CalcChainState(t, x, chain);
    std::vector<double> signs;
    for (Eigen::Index j = 0; j < channels; ++j) signs.push_back(u[j] >= 0 ? 1.0 : -1.0);
    const bool finite = plant.CalcChainForm(t, x, chain, signs.data(), &f, &b);
    if (!finite || !xdot.allFinite() || !chain.allFinite() || !(std::abs(b.determinant()) > 0)) {
      // Name the section that failed first: the dynamics, the measured chain, then f and B.
      std::string cause;
      for (Eigen::Index i = 0; i < nx && cause.empty(); ++i) {
        if (!std::isfinite(xdot[i])) {
          cause = "dynamics." + m.states[static_cast<std::size_t>(i)].name + " = " +
                  FormatNumber(xdot[i]);
        }
      }
      for (Eigen::Index i = 0; i < chain.size() && cause.empty(); ++i) {
        if (!std::isfinite(chain[i])) {
          cause = "chain." + m.outputs[static_cast<std::size_t>(i / n)].name + "." +
                  std::to_string(i % n) + " = " + FormatNumber(chain[i]);
        }
      }
      if (cause.empty()) cause = finite ? "[control] B is singular" : "[control] f or B is not finite";
      ++form.failures;
      form.where.push_back(cause + " at " + where);
      continue;
    }
    // Central difference along the flow: a step moving each state by ~1e-6 of its scale.
    double rate = 0;
    for (Eigen::Index i = 0; i < nx; ++i) rate = std::max(rate, std::abs(xdot[i]) / m.state_scales[i]);
    const double h = std::min(1e-3, 1e-6 / std::max(rate, 1e-12));
    plant.CalcChainState(t + h, x + h * xdot, plus);
    plant.CalcChainState(t - h, x - h * xdot, minus);
    const Eigen::VectorXd yn = f + b * u;
    for (Eigen::Index i = 0; i < channels; ++i) {
      for (int k = 0; k < n; ++k) {
        auto& c = chain_checks[static_cast<std::size_t>(i * n + k)];
        c.computed.push_back((plus[i * n + k] - minus[i * n + k]) / (2 * h));
        c.expected.push_back(k + 1 < n ? chain[i * n + k + 1] : yn[i]);
        c.where.push_back(where);
      }
    }
  }
  return chain_checks;
}

// Reference derivatives of every scenario against central differences of the one below.
std::vector<Check> ReferenceChecks(const PlantEntry& entry, const DeclarativePlant& plant,
                                   const PlantCheckOptions& o, std::mt19937_64& rng) {
  const DeclarativeModel& m = plant.model();
  const int n = m.order;
  const auto channels = static_cast<Eigen::Index>(m.outputs.size());
  std::vector<Check> reference_checks;
  for (const auto& scenario : m.scenarios) {
    const Scenario sc = entry.make_scenario(scenario.name, DefaultValues(scenario.params), plant);
    std::vector<Check> per(static_cast<std::size_t>(channels * n));
    std::vector<double> at(static_cast<std::size_t>(channels * (n + 1))),
        up(at.size()), down(at.size());
    for (int s = 0; s < o.samples; ++s) {
      const double t = sc.horizon_s * (0.01 + 0.98 * Uniform(rng));
      const double h = 1e-5 * std::max(1.0, sc.horizon_s);
      sc.reference->Evaluate(t, n, at.data());
      sc.reference->Evaluate(t + h, n, up.data());
      sc.reference->Evaluate(t - h, n, down.data());
      for (Eigen::Index i = 0; i < channels; ++i) {
        for (int k = 0; k < n; ++k) {
          auto& c = per[static_cast<std::size_t>(i * n + k)];
          const auto base = static_cast<std::size_t>(i * (n + 1) + k);
          c.computed.push_back((up[base] - down[base]) / (2 * h));
          c.expected.push_back(at[base + 1]);
          c.where.push_back("t = " + FormatSignificant(t, 4));
        }
      }
    }
    for (Eigen::Index i = 0; i < channels; ++i) {
      for (int k = 0; k < n; ++k) {
        auto& c = per[static_cast<std::size_t>(i * n + k)];
        c.name = scenario.name + ": d/dt " + m.outputs[static_cast<std::size_t>(i)].name + "_d^(" +
                 std::to_string(k) + ") = [reference] " + m.outputs[static_cast<std::size_t>(i)].name +
                 "." + std::to_string(k + 1);
        reference_checks.push_back(std::move(c));
      }
    }
  }

  return reference_checks;
}

}  // namespace

PlantCheckResult CheckPlant(const std::string& path, const PlantCheckOptions& o) {
  const PlantEntry& entry = LoadPlantFile(path);
  const auto plant_ptr = entry.make_plant(DefaultValues(entry.params), NominalValues(entry.truth));
  const auto& plant = dynamic_cast<const DeclarativePlant&>(*plant_ptr);
  const DeclarativeModel& m = plant.model();
  const int n = m.order;
  std::mt19937_64 rng(o.seed);
  Check form;
  form.name = "f, B finite and B non-singular";
  const std::vector<Check> chain_checks = ChainChecks(plant, o, rng, &form);
  const std::vector<Check> reference_checks = ReferenceChecks(entry, plant, o, rng);

  PlantCheckResult result;
  result.path = path;
  result.plant = m.name;
  result.order = n;
  result.options = o;
  result.form_failures = form.failures;
  result.first_form_failure = form.where.empty() ? "" : form.where.front();
  result.passed = form.failures == 0;
  auto row = [&](const Check& c) {
    PlantCheckRow r;
    r.name = c.name;
    r.worst = c.Worst(&r.at);
    r.ok = r.worst <= o.tolerance;
    result.passed = result.passed && r.ok;
    return r;
  };
  for (const auto& c : chain_checks) result.chain.push_back(row(c));
  for (const auto& c : reference_checks) result.reference.push_back(row(c));
  return result;
}

}  // namespace smctune
