// DeclarativePlant: after a thread's first call, the right-hand side, the measured chain and the
// nominal inverse allocate nothing (counted by a replaced operator new); native code
// (plant.code = native) simulates every shipped plant file exactly as the interpreter does.

#include "smctune/problems/declarative_plant.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <new>

#include "smctune/config/run_config.h"

#include "smctune/problems/plant_check.h"
#include "smctune/problems/plant_file.h"
#include "tests/test_util.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// GCC cannot see that the replaced operator new below uses malloc.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
// The nothrow forms too (std::stable_sort's buffer): under AddressSanitizer, which intercepts
// the forms a program does not replace, a nothrow new would otherwise meet the free() above.
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace smctune {
namespace {

class DeclarativePlantCalls : public ::testing::TestWithParam<std::string> {};

TEST_P(DeclarativePlantCalls, AllocateNothingAfterTheFirstCall) {
  const PlantEntry& entry =
      LoadPlantFile(std::string(SMCTUNE_SOURCE_DIR) + "/problems/" + GetParam());
  const auto plant = entry.make_plant(DefaultValues(entry.params), DefaultValues(entry.truth));
  const Scenario s = entry.make_scenario(entry.scenarios.front().name,
                                         DefaultValues(entry.scenarios.front().params), *plant);
  const int n = plant->chain_order(), m = plant->num_channels();
  Eigen::VectorXd xdot(plant->num_states()), chain(m * n), u(m), reference(m * (n + 1));
  const Eigen::VectorXd nu = Eigen::VectorXd::Constant(m, 0.2);
  u.setConstant(0.1);
  auto calls = [&](double t) {
    plant->CalcDerivatives(t, s.x0, u, xdot);
    plant->CalcChainState(t, s.x0, chain);
    plant->CalcInput(t, s.x0, chain, nu, u);
    s.reference->Evaluate(t, n, reference.data());
  };
  calls(0.0);  // compiles this thread's evaluators
  {
    const long probe = g_allocations.load();
    double* volatile q = new double(1.0);  // the counter sees allocations
    delete q;
    ASSERT_EQ(g_allocations.load(), probe + 1);
  }
  const long before = g_allocations.load();
  for (int k = 0; k < 100; ++k) calls(0.01 * k);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(xdot.allFinite() && chain.allFinite() && u.allFinite());
}

// The whole closed loop of every scenario, under INTSMC and NTSMC with their presets: the native
// code's trajectory, CVODE's statistics included, equals the interpreter's bit for bit (the
// generated code performs the same operations in the same order, ExpressionProgram), so that
// plant.code changes the speed and nothing else.
TEST_P(DeclarativePlantCalls, NativeCodeSimulatesBitForBitLikeTheInterpreter) {
  const std::string file = std::string(SMCTUNE_SOURCE_DIR) + "/problems/" + GetParam();
  const PlantEntry& native = LoadPlantFile(file, PlantCode::kNative);
  ASSERT_NE(&native, &LoadPlantFile(file, PlantCode::kInterpreted));
  for (const auto& scenario : native.scenarios) {
    for (const char* controller : {"intsmc", "ntsmc"}) {
      std::vector<std::string> keys = {"plant.file=" + file, "controller.name=" + std::string(controller),
                                       "scenario.name=" + scenario.name};
      const SimulationResult a = SimulateRun(LoadRunConfig("", keys));
      keys.push_back("plant.code=native");
      const SimulationResult b = SimulateRun(LoadRunConfig("", keys));
      SCOPED_TRACE(scenario.name + ", " + controller);
      ASSERT_EQ(a.status, b.status);
      EXPECT_EQ(a.stats.total_rhs_evals(), b.stats.total_rhs_evals());
      ASSERT_EQ(a.trajectory.time.size(), b.trajectory.time.size());
      const auto same = [](const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
        return x.rows() == y.rows() && x.cols() == y.cols() &&
               std::memcmp(x.data(), y.data(), sizeof(double) * static_cast<std::size_t>(x.size())) == 0;
      };
      EXPECT_TRUE(same(a.trajectory.states, b.trajectory.states));
      EXPECT_TRUE(same(a.trajectory.inputs, b.trajectory.inputs));
      EXPECT_TRUE(same(a.trajectory.errors, b.trajectory.errors));
    }
  }
  EXPECT_TRUE(std::dynamic_pointer_cast<const DeclarativePlant>(
                  std::shared_ptr<const Plant>(native.make_plant(DefaultValues(native.params),
                                                                 DefaultValues(native.truth))))
                  ->model()
                  .native())
      << "the compiler is the one smctune was built with: native code must be available here";
}

INSTANTIATE_TEST_SUITE_P(ShippedFiles, DeclarativePlantCalls,
                         ::testing::ValuesIn(test::ShippedPlantFiles()),
                         [](const auto& param_info) {
                           std::string name = param_info.param;
                           return name.substr(0, name.find('.'));
                         });

}  // namespace
}  // namespace smctune
