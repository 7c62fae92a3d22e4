// ExpressionProgram: values, errors with positions, symbol restrictions, per-thread evaluators.

#include "smctune/core/expression.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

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

}  // namespace
}  // namespace smctune
