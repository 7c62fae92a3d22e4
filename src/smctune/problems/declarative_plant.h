#pragma once
// A plant described by expressions instead of C++ (the plant-file route; the file format and its
// loader are in src/smctune/cli/plant_file.h, the guide in docs/plant-files.md).
//
// The model holds the compiled expressions; DeclarativePlant is one immutable instance of it
// with fixed parameter values, evaluated through per-thread evaluators (ExpressionProgram), so
// instances are re-entrant and the right-hand side allocates nothing after a thread's first call.
//
// Contexts and their symbols (all SI):
//   dynamics   x' = F(x, u, t)          t, states, inputs, parameters, truth, definitions
//   chain      y_i^(k), k < n           t, states, parameters, truth, definitions
//   control    y^(n) = f + B u          t, states, d<k>_<output> (the measured chain),
//                                       <input>_sign (= sign(nu_i - f_i), for a B that depends
//                                       on the sign of the input), parameters, truth, definitions
//   definitions                         as dynamics, each may use the ones declared before it
//   reference  y_d^(k), k <= n          t, settings, parameters, truth
//   initial    x(0)                     settings, parameters, truth
//   events     switching times          parameters, truth

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "smctune/model/plant_entry.h"
#include "smctune/core/expression.h"

namespace smctune {

constexpr int kMaxDeclarativeChannels = 4;

struct DeclarativeModel {
  std::string name, summary, source;  // source: the plant file
  int order = 2;
  std::vector<SignalInfo> states, inputs, outputs;
  Eigen::VectorXd state_scales, state_lower, state_upper;  // check-plant samples inside
  Eigen::VectorXd state_limit_lower, state_limit_upper;     // [limits]: the failure region
  Eigen::VectorXd input_lower, input_upper;                // saturation
  std::vector<ParamSpec> params, truth;
  std::vector<ScenarioEntry> scenarios;  // settings per scenario (each has horizon_s)
  std::vector<GainPreset> presets;
  std::map<std::string, std::string> recommended;
  std::vector<PublishedRmse> published;
  std::vector<std::string> definition_names;

  // Plant program: variables t, states, inputs, input signs, chain symbols, parameters, truth,
  // definitions (in this order; the *_slot fields are the first index of each group).
  std::unique_ptr<ExpressionProgram> plant;
  int t_slot = 0, state_slot = 0, input_slot = 0, sign_slot = 0, chain_slot = 0, param_slot = 0,
      truth_slot = 0, definition_slot = 0;
  std::vector<int> definitions;  // expression indices, evaluated in order
  // The definitions each context needs (indices into `definitions`, ascending): only those are
  // evaluated. b_definitions excludes those of f_definitions that do not depend on a sign.
  std::vector<int> dynamics_definitions, chain_definitions, f_definitions, b_definitions;
  std::vector<int> dynamics;     // per state
  std::vector<int> chain;        // [output * order + k]
  std::vector<int> f;            // per output
  std::vector<int> b;            // [output * inputs + input]
  std::vector<int> events;       // switching times
  int events_active = -1;        // events apply only where this is non-zero (-1: always)

  // Scenario program: variables t, parameters, truth, settings.
  std::unique_ptr<ExpressionProgram> scenario;
  int s_t_slot = 0, s_param_slot = 0, s_truth_slot = 0, s_setting_slot = 0;
  std::vector<std::string> setting_names;  // the same for every scenario
  std::vector<int> reference;  // [output * (order + 1) + k]
  std::vector<int> initial;    // per state

  // Native code requested but not in use: why (empty otherwise).
  std::string native_note;
  bool native() const { return plant && scenario && plant->native() && scenario->native(); }
};

class DeclarativePlant final : public Plant {
 public:
  // `params` and `truth` hold every name of model.params and model.truth.
  DeclarativePlant(std::shared_ptr<const DeclarativeModel> model, const ParamValues& params,
                   const ParamValues& truth);
  std::string_view name() const override { return model_->name; }
  std::vector<double> DiscontinuityTimes() const override { return events_; }
  const DeclarativeModel& model() const { return *model_; }
  // Parameter and truth values in the model's order.
  const std::vector<double>& param_values() const { return params_; }
  const std::vector<double>& truth_values() const { return truth_; }
  // f and B of the chain form at (t, x) with the given input signs (check-plant, tests). Returns
  // false if a value is not finite.
  bool CalcChainForm(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                     const Eigen::Ref<const Eigen::VectorXd>& chain, const double* input_signs,
                     Eigen::VectorXd* f, Eigen::MatrixXd* b) const;

 private:
  void DoCalcDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                         const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void DoCalcChainState(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                        Eigen::Ref<Eigen::VectorXd> chain) const override;
  bool DoCalcInput(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                   const Eigen::Ref<const Eigen::VectorXd>& chain,
                   const Eigen::Ref<const Eigen::VectorXd>& nu,
                   Eigen::Ref<Eigen::VectorXd> u) const override;
  // Loads t, x and the parameters into the thread's evaluator and evaluates the definitions.
  ExpressionProgram::Evaluator& Load(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                     const double* u) const;
  void EvaluateDefinitions(ExpressionProgram::Evaluator& ev, const std::vector<int>& which) const;

  std::shared_ptr<const DeclarativeModel> model_;
  std::vector<double> params_, truth_;
  std::vector<double> events_;
  std::uint64_t id_;  // unique per instance (never reused), see Evaluator::tag
};

// y_d(t) and its derivatives from the model's reference expressions.
class ExpressionReference final : public Reference {
 public:
  ExpressionReference(std::shared_ptr<const DeclarativeModel> model, std::vector<double> values);
  int num_channels() const override { return static_cast<int>(model_->outputs.size()); }
  void Evaluate(double t, int order, double* out) const override;

 private:
  std::shared_ptr<const DeclarativeModel> model_;
  std::vector<double> values_;  // the scenario program's variables except t
};

// The plant-table entry of a model (make_plant, make_scenario over the expressions).
PlantEntry MakeDeclarativeEntry(std::shared_ptr<const DeclarativeModel> model);

}  // namespace smctune
