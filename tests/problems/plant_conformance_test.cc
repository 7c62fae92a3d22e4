// Conformance suite run for every plant of the table and every shipped plant file (Crocoddyl's
// factory habit, in gtest).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "smctune/problems/plant_table.h"
#include "smctune/problems/plant_check.h"
#include "smctune/problems/plant_file.h"
#include "tests/test_util.h"

namespace smctune {
namespace {

class PlantConformance : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    const std::string& p = GetParam();
    entry_ = p.size() > 10 && p.substr(p.size() - 10) == ".plant.ini"
                 ? &LoadPlantFile(std::string(SMCTUNE_SOURCE_DIR) + "/problems/" + p)
                 : &FindPlant(p, "plant.name");
    pair_ = MakePlantPair(*entry_, DefaultValues(entry_->params), DefaultValues(entry_->truth));
    const auto& scenario = entry_->scenarios.front();
    scenario_ = entry_->make_scenario(scenario.name, DefaultValues(scenario.params), *pair_.truth);
  }
  // A state near the default initial state: x0 + 5 % of each state's scale, uniformly.
  Eigen::VectorXd RandomState(std::mt19937& rng) const {
    std::uniform_real_distribution<double> unit(-1, 1);
    Eigen::VectorXd x = scenario_.x0;
    for (int i = 0; i < x.size(); ++i) x[i] += 0.05 * pair_.truth->shape().state_scales[i] * unit(rng);
    return x;
  }
  const PlantEntry* entry_ = nullptr;
  PlantPair pair_;
  Scenario scenario_;
};

TEST_P(PlantConformance, ShapesAreConsistent) {
  const Plant& p = *pair_.truth;
  EXPECT_EQ(p.name(), entry_->name);
  EXPECT_EQ(p.chain_order(), entry_->chain_order);
  ASSERT_EQ(p.shape().inputs.size(), entry_->inputs.size());
  ASSERT_EQ(p.shape().outputs.size(), entry_->outputs.size());
  for (std::size_t j = 0; j < entry_->inputs.size(); ++j) {
    EXPECT_EQ(p.shape().inputs[j].name, entry_->inputs[j].name);
    EXPECT_EQ(p.shape().inputs[j].unit, entry_->inputs[j].unit);
  }
  for (std::size_t i = 0; i < entry_->outputs.size(); ++i) {
    EXPECT_EQ(p.shape().outputs[i].name, entry_->outputs[i].name);
    EXPECT_EQ(p.shape().outputs[i].unit, entry_->outputs[i].unit);
  }
  EXPECT_EQ(p.shape().outputs.front().unit, entry_->output_unit);
  EXPECT_EQ(scenario_.x0.size(), p.num_states());
  EXPECT_EQ(scenario_.reference->num_channels(), p.num_channels());
  EXPECT_TRUE((p.shape().state_scales.array() > 0).all());
  EXPECT_TRUE((p.shape().input_lower.array() < p.shape().input_upper.array()).all());
  for (const auto& preset : entry_->presets) EXPECT_FALSE(preset.gains.empty());
}

TEST_P(PlantConformance, DerivativesWriteEveryEntryAndHaveNoHiddenState) {
  const Plant& p = *pair_.truth;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd x = RandomState(rng);
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(p.num_inputs(), 0.3 * (trial - 10));
    Eigen::VectorXd first = Eigen::VectorXd::Constant(p.num_states(), NAN);
    Eigen::VectorXd second = Eigen::VectorXd::Constant(p.num_states(), NAN);
    p.CalcDerivatives(0.5 * trial, x, u, first);
    p.CalcDerivatives(0.5 * trial, x, u, second);
    EXPECT_TRUE(first.allFinite());
    EXPECT_EQ(first, second);
  }
}

// The nominal inverse: with the controller's model as the plant (nominal truth, no disturbance),
// u = CalcInput(nu) makes y^(n) = nu. y^(n) is the derivative of the measured y^(n-1) along the
// flow, taken by a central difference with h = 1e-6 s; the seed plants' y^(n-1) is affine in the
// state, so only round-off remains, ~eps |y^(n-1)| / h < 1e-8 (tolerance 1e-6 relative + 1e-6).
TEST_P(PlantConformance, NominalInverseProducesTheRequestedChainDerivative) {
  const Plant& p = *pair_.nominal;
  const int n = p.chain_order(), m = p.num_channels();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> nu_dist(-2, 2);
  constexpr double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd x = RandomState(rng);
    Eigen::VectorXd chain(m * n), nu(m), u(m), xdot(p.num_states());
    for (int i = 0; i < m; ++i) nu[i] = nu_dist(rng);
    p.CalcChainState(0, x, chain);
    ASSERT_TRUE(p.CalcInput(0, x, chain, nu, u));
    p.CalcDerivatives(0, x, u, xdot);
    Eigen::VectorXd plus(m * n), minus(m * n);
    p.CalcChainState(0, x + h * xdot, plus);
    p.CalcChainState(0, x - h * xdot, minus);
    for (int i = 0; i < m; ++i) {
      const double derivative = (plus[i * n + n - 1] - minus[i * n + n - 1]) / (2 * h);
      EXPECT_NEAR(derivative, nu[i], 1e-6 * std::abs(nu[i]) + 1e-6) << "trial " << trial;
      // ... and the lower chain entries are derivatives of each other.
      for (int k = 0; k + 1 < n; ++k) {
        const double dk = (plus[i * n + k] - minus[i * n + k]) / (2 * h);
        EXPECT_NEAR(dk, chain[i * n + k + 1], 1e-6 * std::abs(chain[i * n + k + 1]) + 1e-6);
      }
    }
  }
}

TEST_P(PlantConformance, WrongSizesAreInternalErrors) {
  const Plant& p = *pair_.truth;
  Eigen::VectorXd x(p.num_states() + 1), u(p.num_inputs()), xdot(p.num_states());
  EXPECT_DEATH(p.CalcDerivatives(0, x, u, xdot), "internal check failed");
}

std::vector<std::string> AllPlants() {
  std::vector<std::string> plants = PlantNames();
  for (const auto& file : test::ShippedPlantFiles()) plants.push_back(file);
  return plants;
}

INSTANTIATE_TEST_SUITE_P(All, PlantConformance, ::testing::ValuesIn(AllPlants()),
                         [](const auto& param_info) {
                           std::string name = param_info.param;
                           std::replace(name.begin(), name.end(), '.', '_');
                           return name;
                         });

}  // namespace
}  // namespace smctune
