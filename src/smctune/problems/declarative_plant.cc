#include "smctune/problems/declarative_plant.h"

#include <Eigen/LU>
#include <algorithm>
#include <atomic>
#include <cmath>

#include "smctune/core/config_error.h"

namespace smctune {
namespace {

using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDeclarativeChannels, 1>;
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0,
                                  kMaxDeclarativeChannels, kMaxDeclarativeChannels>;

PlantShape DeclarativeShape(const DeclarativeModel& m) {
  PlantShape shape;
  shape.states = m.states;
  shape.inputs = m.inputs;
  shape.outputs = m.outputs;
  shape.chain_order = m.order;
  shape.state_scales = m.state_scales;
  shape.input_lower = m.input_lower;
  shape.input_upper = m.input_upper;
  shape.state_limit_lower = m.state_limit_lower;
  shape.state_limit_upper = m.state_limit_upper;
  return shape;
}

std::vector<double> InOrder(const std::vector<ParamSpec>& specs, const ParamValues& values) {
  std::vector<double> v;
  for (const auto& s : specs) v.push_back(Get(values, s.name));
  return v;
}

double Sign(double v) { return v >= 0.0 ? 1.0 : -1.0; }

// u = B^-1 w by LU with partial pivoting at the fixed size N: the same algorithm as at the
// dynamic size, without its run-time loops over the size (the 2-channel robot's inverse spent
// about 6 % of a run in the dynamic-size factorisation). False if B is singular.
template <int N>
bool SolveFixed(const SmallMatrix& b, const SmallVector& w, Eigen::Ref<Eigen::VectorXd> u) {
  const Eigen::PartialPivLU<Eigen::Matrix<double, N, N>> lu(b);
  if (!(std::abs(lu.determinant()) > 0.0)) return false;
  u = lu.solve(Eigen::Matrix<double, N, 1>(w));
  return true;
}

std::uint64_t NextInstanceId() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

DeclarativePlant::DeclarativePlant(std::shared_ptr<const DeclarativeModel> model,
                                   const ParamValues& params, const ParamValues& truth)
    : Plant(DeclarativeShape(*model)),
      model_(std::move(model)),
      params_(InOrder(model_->params, params)),
      truth_(InOrder(model_->truth, truth)),
      id_(NextInstanceId()) {
  const DeclarativeModel& m = *model_;
  auto& ev = m.plant->ThreadEvaluator();
  double* v = ev.variables();
  std::copy(params_.begin(), params_.end(), v + m.param_slot);
  std::copy(truth_.begin(), truth_.end(), v + m.truth_slot);
  ev.tag = id_;
  if (m.events_active < 0 || ev.Evaluate(m.events_active) != 0.0) {
    for (int e : m.events) events_.push_back(ev.Evaluate(e));
  }
}

void DeclarativePlant::EvaluateDefinitions(ExpressionProgram::Evaluator& ev,
                                           const std::vector<int>& which) const {
  double* v = ev.variables() + model_->definition_slot;
  for (int d : which) v[d] = ev.Evaluate(model_->definitions[static_cast<std::size_t>(d)]);
}

ExpressionProgram::Evaluator& DeclarativePlant::Load(double t,
                                                     const Eigen::Ref<const Eigen::VectorXd>& x,
                                                     const double* u) const {
  const DeclarativeModel& m = *model_;
  auto& ev = m.plant->ThreadEvaluator();
  double* v = ev.variables();
  v[m.t_slot] = t;
  for (Eigen::Index i = 0; i < x.size(); ++i) v[m.state_slot + i] = x[i];
  const auto inputs = static_cast<int>(m.inputs.size());
  for (int j = 0; j < inputs; ++j) v[m.input_slot + j] = u != nullptr ? u[j] : std::nan("");
  if (ev.tag != id_) {
    std::copy(params_.begin(), params_.end(), v + m.param_slot);
    std::copy(truth_.begin(), truth_.end(), v + m.truth_slot);
    ev.tag = id_;
  }
  return ev;
}

void DeclarativePlant::DoCalcDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                         const Eigen::Ref<const Eigen::VectorXd>& u,
                                         Eigen::Ref<Eigen::VectorXd> xdot) const {
  auto& ev = Load(t, x, u.data());
  // In the dynamics an input's sign is the sign of the input itself.
  for (Eigen::Index j = 0; j < u.size(); ++j) ev.variables()[model_->sign_slot + j] = Sign(u[j]);
  EvaluateDefinitions(ev, model_->dynamics_definitions);
  for (std::size_t i = 0; i < model_->dynamics.size(); ++i) {
    xdot[static_cast<Eigen::Index>(i)] = ev.Evaluate(model_->dynamics[i]);
  }
}

void DeclarativePlant::DoCalcChainState(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                        Eigen::Ref<Eigen::VectorXd> chain) const {
  auto& ev = Load(t, x, nullptr);
  EvaluateDefinitions(ev, model_->chain_definitions);
  for (std::size_t k = 0; k < model_->chain.size(); ++k) {
    chain[static_cast<Eigen::Index>(k)] = ev.Evaluate(model_->chain[k]);
  }
}

bool DeclarativePlant::CalcChainForm(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                     const Eigen::Ref<const Eigen::VectorXd>& chain,
                                     const double* input_signs, Eigen::VectorXd* f,
                                     Eigen::MatrixXd* b) const {
  const DeclarativeModel& m = *model_;
  auto& ev = Load(t, x, nullptr);
  double* v = ev.variables();
  for (Eigen::Index k = 0; k < chain.size(); ++k) v[m.chain_slot + k] = chain[k];
  const auto channels = static_cast<Eigen::Index>(m.outputs.size());
  for (Eigen::Index j = 0; j < channels; ++j) v[m.sign_slot + j] = input_signs[j];
  EvaluateDefinitions(ev, m.f_definitions);
  EvaluateDefinitions(ev, m.b_definitions);
  f->resize(channels);
  b->resize(channels, channels);
  for (Eigen::Index i = 0; i < channels; ++i) {
    (*f)[i] = ev.Evaluate(m.f[static_cast<std::size_t>(i)]);
    for (Eigen::Index j = 0; j < channels; ++j) {
      (*b)(i, j) = ev.Evaluate(m.b[static_cast<std::size_t>(i * channels + j)]);
    }
  }
  return f->allFinite() && b->allFinite();
}

bool DeclarativePlant::DoCalcInput(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                   const Eigen::Ref<const Eigen::VectorXd>& chain,
                                   const Eigen::Ref<const Eigen::VectorXd>& nu,
                                   Eigen::Ref<Eigen::VectorXd> u) const {
  const DeclarativeModel& m = *model_;
  auto& ev = Load(t, x, nullptr);
  double* v = ev.variables();
  for (Eigen::Index k = 0; k < chain.size(); ++k) v[m.chain_slot + k] = chain[k];
  const auto channels = static_cast<Eigen::Index>(m.outputs.size());
  // f first (it may not depend on the signs), then the signs of nu - f, then B.
  for (Eigen::Index j = 0; j < channels; ++j) v[m.sign_slot + j] = 1.0;
  EvaluateDefinitions(ev, m.f_definitions);
  SmallVector w(channels);
  for (Eigen::Index i = 0; i < channels; ++i) {
    w[i] = nu[i] - ev.Evaluate(m.f[static_cast<std::size_t>(i)]);
  }
  for (Eigen::Index j = 0; j < channels; ++j) v[m.sign_slot + j] = Sign(w[j]);
  EvaluateDefinitions(ev, m.b_definitions);
  SmallMatrix b(channels, channels);
  for (Eigen::Index i = 0; i < channels; ++i) {
    for (Eigen::Index j = 0; j < channels; ++j) {
      b(i, j) = ev.Evaluate(m.b[static_cast<std::size_t>(i * channels + j)]);
    }
  }
  if (!b.allFinite() || !w.allFinite()) return false;
  static_assert(kMaxDeclarativeChannels == 4, "a fixed-size solve per channel count");
  switch (channels) {
    case 1: u[0] = w[0] / b(0, 0); break;
    case 2: if (!SolveFixed<2>(b, w, u)) return false; break;
    case 3: if (!SolveFixed<3>(b, w, u)) return false; break;
    default: if (!SolveFixed<4>(b, w, u)) return false; break;
  }
  return u.allFinite();
}

ExpressionReference::ExpressionReference(std::shared_ptr<const DeclarativeModel> model,
                                         std::vector<double> values)
    : model_(std::move(model)), values_(std::move(values)) {}

void ExpressionReference::Evaluate(double t, int order, double* out) const {
  const DeclarativeModel& m = *model_;
  SMCTUNE_CHECK(order <= m.order);
  auto& ev = m.scenario->ThreadEvaluator();
  double* v = ev.variables();
  v[m.s_t_slot] = t;
  std::copy(values_.begin(), values_.end(), v + m.s_t_slot + 1);
  const int channels = num_channels();
  for (int i = 0; i < channels; ++i) {
    for (int k = 0; k <= order; ++k) {
      out[i * (order + 1) + k] =
          ev.Evaluate(m.reference[static_cast<std::size_t>(i * (m.order + 1) + k)]);
    }
  }
}

PlantEntry MakeDeclarativeEntry(std::shared_ptr<const DeclarativeModel> model) {
  PlantEntry e;
  e.name = model->name;
  e.summary = model->summary;
  e.params = model->params;
  e.truth = model->truth;
  e.scenarios = model->scenarios;
  e.presets = model->presets;
  e.recommended = model->recommended;
  e.published = model->published;
  e.file = model->source;
  e.chain_order = model->order;
  e.output_unit = model->outputs.empty() ? "" : model->outputs.front().unit;
  e.outputs = model->outputs;
  e.inputs = model->inputs;
  e.make_plant = [model](const ParamValues& params, const ParamValues& truth) {
    return std::make_unique<DeclarativePlant>(model, params, truth);
  };
  e.make_scenario = [model](const std::string& name, const ParamValues& values,
                            const Plant& truth) {
    const auto& plant = dynamic_cast<const DeclarativePlant&>(truth);
    const DeclarativeModel& m = *model;
    // The scenario program's variables after t: parameters, truth, settings.
    std::vector<double> v = plant.param_values();
    v.insert(v.end(), plant.truth_values().begin(), plant.truth_values().end());
    for (const auto& s : m.setting_names) v.push_back(Get(values, s));
    Scenario s;
    s.name = name;
    s.horizon_s = Get(values, "horizon_s");
    auto& ev = m.scenario->ThreadEvaluator();
    ev.variables()[m.s_t_slot] = 0.0;
    std::copy(v.begin(), v.end(), ev.variables() + m.s_t_slot + 1);
    s.x0.resize(static_cast<Eigen::Index>(m.states.size()));
    Violations bad;
    for (std::size_t i = 0; i < m.initial.size(); ++i) {
      s.x0[static_cast<Eigen::Index>(i)] = ev.Evaluate(m.initial[i]);
      if (!std::isfinite(s.x0[static_cast<Eigen::Index>(i)])) {
        bad.AddMessage(m.source + ": [initial] " + m.states[i].name + " = " +
                       m.scenario->text(m.initial[i]) + " is not finite in scenario " + name);
      }
    }
    bad.ThrowIfAny();
    s.reference = std::make_shared<ExpressionReference>(model, std::move(v));
    return s;
  };
  return e;
}

}  // namespace smctune
