#include "smctune/model/plant.h"

#include <cmath>

#include "smctune/core/config_error.h"

namespace smctune {

Plant::Plant(PlantShape shape) : shape_(std::move(shape)) {
  if (shape_.state_limit_lower.size() == 0) {
    shape_.state_limit_lower = Eigen::VectorXd::Constant(num_states(), -HUGE_VAL);
  }
  if (shape_.state_limit_upper.size() == 0) {
    shape_.state_limit_upper = Eigen::VectorXd::Constant(num_states(), HUGE_VAL);
  }
  SMCTUNE_CHECK(shape_.state_limit_lower.size() == num_states() &&
                shape_.state_limit_upper.size() == num_states());
  SMCTUNE_CHECK(shape_.chain_order >= 2);
  SMCTUNE_CHECK(shape_.inputs.size() == shape_.outputs.size());
  SMCTUNE_CHECK(shape_.state_scales.size() == num_states());
  SMCTUNE_CHECK(shape_.input_lower.size() == num_inputs());
  SMCTUNE_CHECK(shape_.input_upper.size() == num_inputs());
}

void Plant::CalcDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                            const Eigen::Ref<const Eigen::VectorXd>& u,
                            Eigen::Ref<Eigen::VectorXd> xdot) const {
  SMCTUNE_CHECK(x.size() == num_states() && u.size() == num_inputs() &&
                xdot.size() == num_states());
  DoCalcDerivatives(t, x, u, xdot);
}

void Plant::CalcChainState(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                           Eigen::Ref<Eigen::VectorXd> chain) const {
  SMCTUNE_CHECK(x.size() == num_states() && chain.size() == num_channels() * chain_order());
  DoCalcChainState(t, x, chain);
}

bool Plant::CalcInput(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                      const Eigen::Ref<const Eigen::VectorXd>& chain,
                      const Eigen::Ref<const Eigen::VectorXd>& nu,
                      Eigen::Ref<Eigen::VectorXd> u) const {
  SMCTUNE_CHECK(x.size() == num_states() && chain.size() == num_channels() * chain_order() &&
                nu.size() == num_channels() && u.size() == num_inputs());
  return DoCalcInput(t, x, chain, nu, u);
}

}  // namespace smctune
