#pragma once
// Arithmetic expressions over named variables, parsed and compiled by muparser (the only unit
// that includes it).
//
// An ExpressionProgram is built once (variables, then expressions) and is immutable afterwards.
// Evaluation state lives in a per-thread Evaluator, compiled from the program on first use in a
// thread, so that one program can serve many immutable plant instances on many threads. After
// that first use, setting variables and evaluating allocate nothing.
//
// Native code (on request, CompileNative): the program's bytecode translated to C++ and compiled
// into a cached shared object (NativeLibrary), evaluated instead of muparser's interpreter with
// results equal bit for bit (the same operations in the same order, the same functions).
//
// Syntax (muparser): + - * / ^, unary minus, comparisons (< <= > >= == !=), && ||, the ternary
// c ? a : b, functions sin cos tan asin acos atan sinh cosh tanh exp ln log10 sqrt abs sign
// min max rint, atan2(y, x), and the constant pi.

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "smctune/core/native_library.h"

namespace smctune {

struct ExpressionError : std::runtime_error {
  enum class Kind { kSyntax, kUnknownSymbol, kSymbolNotAllowed };
  ExpressionError(Kind kind, std::string detail, int position, std::string token);
  Kind kind;
  std::string detail;  // muparser's message, or what is wrong with the symbol
  int position;        // 0-based character position in the expression (-1 if unknown)
  std::string token;   // the offending token or symbol
};

class ExpressionProgram {
 public:
  explicit ExpressionProgram(std::vector<std::string> variables);
  ~ExpressionProgram();
  ExpressionProgram(const ExpressionProgram&) = delete;
  ExpressionProgram& operator=(const ExpressionProgram&) = delete;

  // Names a variable may not take (functions and constants of the syntax).
  static const std::vector<std::string>& ReservedNames();
  // The longest variable name the syntax accepts (muparser's limit).
  static constexpr int kMaxNameLength = 100;

  const std::vector<std::string>& variables() const { return variables_; }
  int num_variables() const { return static_cast<int>(variables_.size()); }
  // Index of a variable; -1 if absent.
  int VariableIndex(const std::string& name) const;

  // Checks and adds an expression; `allowed` lists the variables it may use (empty: all).
  // Returns its index. Throws ExpressionError.
  int Add(const std::string& text, const std::vector<std::string>& allowed = {});
  int num_expressions() const { return static_cast<int>(texts_.size()); }
  // The variables an expression uses (indices into variables(), ascending).
  const std::vector<int>& UsedVariables(int expression) const {
    return used_[static_cast<std::size_t>(expression)];
  }
  const std::string& text(int expression) const { return texts_[static_cast<std::size_t>(expression)]; }

  class Evaluator;
  // The calling thread's evaluator of this program.
  Evaluator& ThreadEvaluator() const;

  // Compiles every expression to machine code and evaluates them natively from then on. The
  // generated code performs muparser's bytecode operation by operation, in the same order,
  // calling the same functions (through their addresses), with floating-point contraction off:
  // the results equal the interpreter's bit for bit. Call it after the last Add and before the
  // program is shared between threads. Returns false with *why (an expression the generator does
  // not translate, no compiler, a compiler error) and stays interpreted.
  bool CompileNative(const NativeCodeOptions& options, std::string* why);
  bool native() const { return native_ != nullptr; }
  // The C++ source CompileNative compiles; empty if an expression cannot be translated.
  std::string NativeSource() const;
  // The shared object native evaluation runs (null while interpreted).
  const NativeLibrary* native_library() const { return native_library_.get(); }

 private:
  using NativeFunction = double (*)(const double* variables, void* const* functions);
  // The C++ source of every expression and the function addresses it calls; "" with the first
  // untranslatable expression's text in *untranslatable.
  std::string GenerateNative(std::vector<void*>* functions, std::string* untranslatable) const;

  std::vector<std::string> variables_;
  std::vector<std::string> texts_;
  std::vector<std::vector<int>> used_;
  std::shared_ptr<const int> token_;  // identifies this program in the per-thread caches
  // Native code: the functions it calls (addresses in this process, passed at each call), the
  // loaded library and its table of functions (one per expression).
  std::vector<void*> native_functions_;
  std::shared_ptr<const NativeLibrary> native_library_;
  const NativeFunction* native_ = nullptr;
};

class ExpressionProgram::Evaluator {
 public:
  explicit Evaluator(const ExpressionProgram& program);
  ~Evaluator();
  double* variables() { return values_.data(); }
  double Evaluate(int expression) const {
    if (program_.native_ != nullptr) {
      return program_.native_[expression](values_.data(), program_.native_functions_.data());
    }
    return Interpret(expression);
  }
  // Free for the owner's use: e.g. the id of the instance whose constants the variables hold,
  // so that they are copied in only when another instance used this evaluator last.
  std::uint64_t tag = 0;

 private:
  double Interpret(int expression) const;  // muparser
  const ExpressionProgram& program_;
  std::vector<double> values_;
  struct Parsers;
  std::unique_ptr<Parsers> parsers_;
};

}  // namespace smctune
