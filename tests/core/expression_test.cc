// ExpressionProgram: values, errors with positions, symbol restrictions, per-thread evaluators.

#include "smctune/core/expression.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <thread>
#include <unistd.h>

namespace smctune {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(ExpressionProgram, EvaluatesWithTheBoundVariables) {
  ExpressionProgram p({"t", "x", "k"});
  const int e = p.Add("k*x^2 + (t > 1 ? 10 : 0) + atan2(1, 1) - pi/4 + sign(-x) + max(t, 3)");
  auto& ev = p.ThreadEvaluator();
  ev.variables()[0] = 2;  // t
  ev.variables()[1] = 3;  // x
  ev.variables()[2] = 0.5;
  EXPECT_DOUBLE_EQ(ev.Evaluate(e), 0.5 * 9 + 10 + 0 - 1 + 3);
}

TEST(ExpressionProgram, ReportsSyntaxErrorsAndUnknownSymbolsWithTheirPosition) {
  ExpressionProgram p({"x"});
  try {
    p.Add("(x + 1))");
    FAIL();
  } catch (const ExpressionError& e) {
    EXPECT_EQ(e.kind, ExpressionError::Kind::kSyntax);
    EXPECT_EQ(e.position, 7);
    EXPECT_THAT(e.detail, Not(HasSubstr("at position")));  // the caller reports it
  }
  try {
    p.Add("x + y");
    FAIL();
  } catch (const ExpressionError& e) {
    EXPECT_EQ(e.kind, ExpressionError::Kind::kUnknownSymbol);
    EXPECT_EQ(e.token, "y");
    EXPECT_EQ(e.position, 4);
  }
  EXPECT_EQ(p.num_expressions(), 0);
}

// Found by the plant-file fuzzer: a name muparser refuses (here longer than its 100 characters)
// escaped as mu::ParserError and terminated the process; it is an ExpressionError.
TEST(ExpressionProgram, ANameTheSyntaxRefusesIsAnExpressionError) {
  const std::string name(ExpressionProgram::kMaxNameLength + 1, 'a');
  ExpressionProgram program({"x", name});
  try {
    program.Add("x + 1");
    ADD_FAILURE() << "accepted";
  } catch (const ExpressionError& e) {
    EXPECT_EQ(e.kind, ExpressionError::Kind::kSyntax);
    EXPECT_EQ(e.token, name);
  }
  ExpressionProgram longest({std::string(ExpressionProgram::kMaxNameLength, 'a')});
  EXPECT_NO_THROW(longest.Add("2 * " + std::string(ExpressionProgram::kMaxNameLength, 'a')));
}

TEST(ExpressionProgram, RestrictsSymbolsToTheAllowedOnes) {
  ExpressionProgram p({"x", "u"});
  EXPECT_EQ(p.Add("2*x", {"x"}), 0);
  try {
    p.Add("x + u", {"x"});
    FAIL();
  } catch (const ExpressionError& e) {
    EXPECT_EQ(e.kind, ExpressionError::Kind::kSymbolNotAllowed);
    EXPECT_EQ(e.token, "u");
  }
}

TEST(ExpressionProgram, EachThreadHasItsOwnEvaluator) {
  ExpressionProgram p({"x"});
  const int e = p.Add("3*x");
  auto* main_evaluator = &p.ThreadEvaluator();
  EXPECT_EQ(main_evaluator, &p.ThreadEvaluator());  // compiled once per thread
  main_evaluator->variables()[0] = 1;
  double other = 0;
  std::thread([&] {
    auto& ev = p.ThreadEvaluator();
    ev.variables()[0] = 5;
    other = ev.Evaluate(e);
  }).join();
  EXPECT_EQ(other, 15);
  EXPECT_EQ(main_evaluator->Evaluate(e), 3);  // untouched by the other thread
}

TEST(ExpressionProgram, ADeadProgramsEvaluatorIsNeverReused) {
  // A new program may be allocated where a dead one was; it must get a fresh evaluator.
  for (int k = 0; k < 50; ++k) {
    ExpressionProgram p({"x"});
    const int e = p.Add(k % 2 ? "x + 1" : "x + 2");
    auto& ev = p.ThreadEvaluator();
    ev.variables()[0] = 0;
    ASSERT_EQ(ev.Evaluate(e), k % 2 ? 1 : 2);
  }
}

// --- Native code ----------------------------------------------------------------------------------

// A cache folder of this test process (never the user's), removed when the tests end.
std::string TestCacheDir() {
  return (std::filesystem::temp_directory_path() /
          ("smctune_expression_test_" + std::to_string(::getpid())))
      .string();
}

class RemoveTestCache : public ::testing::Environment {
 public:
  void TearDown() override { std::filesystem::remove_all(TestCacheDir()); }
};
const auto* const kRemoveTestCache = ::testing::AddGlobalTestEnvironment(new RemoveTestCache);

NativeCodeOptions TestNativeOptions() {
  NativeCodeOptions o;
  o.cache_dir = TestCacheDir();
  return o;
}

bool SameBits(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return true;
  return std::memcmp(&a, &b, sizeof(double)) == 0;
}

// Every construct the generator translates: each bytecode token kind (variables, values, x^2..x^4,
// a*x + b, the four operations, pow, comparisons, logic, nested ternaries, unary signs, fixed
// and variadic functions, folded constants), and values that make infinities, NaNs and signed
// zeros.
const std::vector<std::string>& CoveringExpressions() {
  static const std::vector<std::string> texts = {
      "x", "1.5", "pi", "-x", "+x", "-(-y)", "x^2", "y^3", "z^4", "3*x", "3*x + 1", "x*3 - 2",
      "(x + y)^2", "x^y", "(x - y)^(z/3)", "2^-x", "x/y", "x/(y - y)", "-x*y/z + x - y",
      "x < y", "x <= y", "x > y", "x >= y", "x == y", "x != y", "x > 0 && y > 0", "x > 0 || y > 0",
      "x > 0 ? y : z", "x > 0 ? (y > 0 ? 1 : 2) : (z > 0 ? 3 : 4)",
      "(x > y ? x : y) + (z < 0 ? -z : z) * 2", "x ? y : z",
      "sin(x) + cos(y) - tan(z)", "asin(x/10) + acos(y/10) + atan(z)", "atan2(y, x)",
      "sinh(x/4) + cosh(y/4) + tanh(z)", "exp(x/3) + ln(abs(y) + 1) + log10(abs(z) + 2)",
      "sqrt(x)", "sqrt(abs(x))", "sign(x) + sign(y - y)", "rint(x*2.5)", "abs(x) - abs(-y)",
      "min(x, y)", "max(x, y, z)", "min(x, y, z, 1, -1)", "sum(x, y, z)", "avg(x, y)",
      "2*pi*x + 3*4 - 12/5", "x*(y + z*(x - y*(z + x)))", "0*x", "-0*x", "x - x",
      "(x > 0) * y + (x <= 0) * z", "atan2(-0, -1) * x"};
  return texts;
}

TEST(ExpressionProgram, NativeCodeEqualsTheInterpreterBitForBit) {
  ExpressionProgram interpreted({"x", "y", "z"}), native({"x", "y", "z"});
  for (const auto& text : CoveringExpressions()) {
    interpreted.Add(text);
    native.Add(text);
  }
  ASSERT_FALSE(native.NativeSource().empty());
  std::string why;
  ASSERT_TRUE(native.CompileNative(TestNativeOptions(), &why)) << why;
  ASSERT_TRUE(native.native());
  EXPECT_FALSE(interpreted.native());
  auto& a = interpreted.ThreadEvaluator();
  auto& b = native.ThreadEvaluator();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> wide(-5.0, 5.0);
  const std::vector<double> special = {0.0, -0.0, 1.0, -1.0, 2.0, 0.5, 1e-300, -1e300};
  for (int point = 0; point < 400; ++point) {
    for (int i = 0; i < 3; ++i) {
      const double v = point < 64 ? special[static_cast<std::size_t>((point >> (2 * i)) % 8)] : wide(rng);
      a.variables()[i] = v;
      b.variables()[i] = v;
    }
    for (int e = 0; e < native.num_expressions(); ++e) {
      const double want = a.Evaluate(e), got = b.Evaluate(e);
      ASSERT_TRUE(SameBits(want, got))
          << native.text(e) << " at x = " << a.variables()[0] << ", y = " << a.variables()[1]
          << ", z = " << a.variables()[2] << ": interpreted " << want << ", native " << got;
    }
  }
}

TEST(ExpressionProgram, NativeCodeIsLoadedFromTheCacheTheSecondTime) {
  const auto options = TestNativeOptions();
  std::string why;
  ExpressionProgram first({"x"});
  first.Add("x * 7 + 0.25");
  ASSERT_TRUE(first.CompileNative(options, &why)) << why;
  ExpressionProgram second({"x"});
  second.Add("x * 7 + 0.25");
  ASSERT_TRUE(second.CompileNative(options, &why)) << why;
  EXPECT_TRUE(first.native_library()->compiled());
  EXPECT_FALSE(second.native_library()->compiled());
  EXPECT_EQ(second.native_library()->path(), first.native_library()->path());
  second.ThreadEvaluator().variables()[0] = 2;
  EXPECT_EQ(second.ThreadEvaluator().Evaluate(0), 14.25);
}

TEST(ExpressionProgram, WithoutACompilerNativeCodeFailsAndTheProgramStaysInterpreted) {
  NativeCodeOptions options = TestNativeOptions();
  options.compiler = "/nonexistent/c++";
  ExpressionProgram p({"x"});
  p.Add("x * 11 - 0.125");  // a source no other test compiles: not in the cache
  std::string why;
  EXPECT_FALSE(p.CompileNative(options, &why));
  EXPECT_THAT(why, HasSubstr("/nonexistent/c++"));
  EXPECT_FALSE(p.native());
  p.ThreadEvaluator().variables()[0] = 1;
  EXPECT_EQ(p.ThreadEvaluator().Evaluate(0), 10.875);
}

TEST(ExpressionProgram, AConstructNativeCodeDoesNotTranslateKeepsTheInterpreter) {
  ExpressionProgram p({"x", "y"});
  p.Add("x + 1");
  p.Add("y = 2*x");  // muparser's assignment: not generated
  EXPECT_TRUE(p.NativeSource().empty());
  std::string why;
  EXPECT_FALSE(p.CompileNative(TestNativeOptions(), &why));
  EXPECT_THAT(why, HasSubstr("y = 2*x"));
  EXPECT_FALSE(p.native());
}

}  // namespace
}  // namespace smctune
