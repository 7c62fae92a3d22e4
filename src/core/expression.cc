#include "smctune/core/expression.h"

#include <muParser.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace smctune {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Atan2(double y, double x) { return std::atan2(y, x); }

static_assert(ExpressionProgram::kMaxNameLength == mu::MaxLenIdentifier);

// A muparser parser with smctune's functions and constants, variables bound to `values`. A name
// muparser refuses (callers check names first) is an ExpressionError, never a mu::ParserError
// escaping to the caller.
void Configure(mu::Parser* p, const std::vector<std::string>& names, double* values) {
  p->DefineConst("pi", kPi);
  p->DefineFun("atan2", Atan2);
  for (std::size_t i = 0; i < names.size(); ++i) {
    try {
      p->DefineVar(names[i], values + i);
    } catch (const mu::Parser::exception_type& e) {
      throw ExpressionError(ExpressionError::Kind::kSyntax,
                            "the symbol name '" + names[i] + "' is not accepted: " + e.GetMsg(),
                            -1, names[i]);
    }
  }
}

// Compiles `text` on `p` (muparser compiles to bytecode on the first Eval) and translates its
// errors.
void Compile(mu::Parser* p, const std::string& text) {
  try {
    p->SetExpr(text);
    p->Eval();
  } catch (const mu::Parser::exception_type& e) {
    const bool unknown = e.GetCode() == mu::ecUNASSIGNABLE_TOKEN;
    // muparser ends some messages with " at position N"; the caller reports the position.
    std::string message = e.GetMsg();
    const auto at = message.rfind(" at position ");
    if (at != std::string::npos) message.erase(at);
    throw ExpressionError(unknown ? ExpressionError::Kind::kUnknownSymbol
                                  : ExpressionError::Kind::kSyntax,
                          message, e.GetPos(), e.GetToken());
  }
}

// The per-thread caches: evaluators by program, found by the program's token (a program that
// died leaves an expired entry, reclaimed on the next insertion).
struct CacheEntry {
  std::weak_ptr<const int> token;
  const int* key = nullptr;
  std::unique_ptr<ExpressionProgram::Evaluator> evaluator;
};

}  // namespace

ExpressionError::ExpressionError(Kind k, std::string d, int p, std::string t)
    : std::runtime_error(d), kind(k), detail(std::move(d)), position(p), token(std::move(t)) {}

struct ExpressionProgram::Evaluator::Parsers {
  std::vector<std::unique_ptr<mu::Parser>> parsers;
};

ExpressionProgram::ExpressionProgram(std::vector<std::string> variables)
    : variables_(std::move(variables)), token_(std::make_shared<const int>(0)) {}

ExpressionProgram::~ExpressionProgram() = default;

const std::vector<std::string>& ExpressionProgram::ReservedNames() {
  static const std::vector<std::string> names = {
      "pi",   "_pi",   "_e",   "sin",  "cos",  "tan",  "asin", "acos",  "atan", "atan2",
      "sinh", "cosh",  "tanh", "asinh", "acosh", "atanh", "log2", "log10", "log", "ln",
      "exp",  "sqrt",  "sign", "rint", "abs",  "min",  "max",  "sum",   "avg"};
  return names;
}

int ExpressionProgram::VariableIndex(const std::string& name) const {
  const auto it = std::find(variables_.begin(), variables_.end(), name);
  return it == variables_.end() ? -1 : static_cast<int>(it - variables_.begin());
}

int ExpressionProgram::Add(const std::string& text, const std::vector<std::string>& allowed) {
  std::vector<double> values(variables_.size(), 0.0);
  mu::Parser p;
  Configure(&p, variables_, values.data());
  Compile(&p, text);
  std::vector<int> used;
  for (const auto& entry : p.GetUsedVar()) {
    const std::string& name = entry.first;
    used.push_back(VariableIndex(name));
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
      const auto at = text.find(name);
      throw ExpressionError(ExpressionError::Kind::kSymbolNotAllowed,
                            "symbol '" + name + "' is not available here",
                            at == std::string::npos ? -1 : static_cast<int>(at), name);
    }
  }
  std::sort(used.begin(), used.end());
  texts_.push_back(text);
  used_.push_back(std::move(used));
  return static_cast<int>(texts_.size()) - 1;
}

ExpressionProgram::Evaluator::Evaluator(const ExpressionProgram& program)
    : values_(program.variables_.size(), std::nan("")), parsers_(std::make_unique<Parsers>()) {
  for (const auto& text : program.texts_) {
    auto p = std::make_unique<mu::Parser>();
    Configure(p.get(), program.variables_, values_.data());
    Compile(p.get(), text);  // checked when added: cannot throw here
    parsers_->parsers.push_back(std::move(p));
  }
}

ExpressionProgram::Evaluator::~Evaluator() = default;

double ExpressionProgram::Evaluator::Evaluate(int expression) const {
  return parsers_->parsers[static_cast<std::size_t>(expression)]->Eval();
}

ExpressionProgram::Evaluator& ExpressionProgram::ThreadEvaluator() const {
  thread_local std::vector<CacheEntry> cache;
  thread_local std::size_t last = 0;  // index of the entry used last (the common case)
  const int* key = token_.get();
  // An expired entry may share the address of a live token: compare only live entries.
  if (last < cache.size() && cache[last].key == key && !cache[last].token.expired()) {
    return *cache[last].evaluator;
  }
  for (std::size_t i = 0; i < cache.size(); ++i) {
    if (cache[i].key == key && !cache[i].token.expired()) {
      last = i;
      return *cache[i].evaluator;
    }
  }
  cache.erase(std::remove_if(cache.begin(), cache.end(),
                             [](const CacheEntry& e) { return e.token.expired(); }),
              cache.end());
  cache.push_back({token_, key, std::make_unique<Evaluator>(*this)});
  last = cache.size() - 1;
  return *cache.back().evaluator;
}

}  // namespace smctune
