#include "smctune/core/expression.h"

#include <muParser.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

#include "smctune/core/config_error.h"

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

// --- Native code: muparser's bytecode (its RPN) as C++ -------------------------------------------
//
// The interpreter (ParserBase::ParseCmdCodeBulk, muparser 2.3) runs a value stack; the generated
// function keeps each stack slot in a local s1, s2, ... and performs the same operation per
// token. muparser's functions are written out as their definitions (muParserTemplateMagic.h:
// sin(v) is the C library's sin, abs(v) is (v >= 0) ? v : -v, ...) and compiled with
// -fno-builtin, so the compiler cannot fold or substitute a library call: every result is
// rounded exactly as the interpreter rounds it. Any other function is called through the address
// the bytecode holds (passed in at each call, so a cached library is valid in every process).
// Unknown tokens make the expression untranslatable.

// muparser's built-in functions of one argument, as C (with `@` for the argument).
struct InlineFunction {
  void* address;
  std::string pattern;
};

// The address muparser's Parser binds to a unary infix operator or a function, read from the
// bytecode of `text` (one variable x).
void* BoundFunction(const std::string& text) {
  double x = 0.0;
  mu::Parser p;
  p.DefineVar("x", &x);
  p.SetExpr(text);
  p.Eval();
  const mu::SToken* tok = p.GetByteCode().GetBase();
  for (; tok->Cmd != mu::cmEND; ++tok) {
    if (tok->Cmd == mu::cmFUNC) return reinterpret_cast<void*>(tok->Fun.cb._pRawFun);
  }
  return nullptr;
}

const std::vector<InlineFunction>& InlineFunctions() {
  static const std::vector<InlineFunction> table = [] {
    std::vector<InlineFunction> t;
    for (const char* name : {"sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh",
                             "log10", "exp", "sqrt"}) {
      t.push_back({BoundFunction(std::string(name) + "(x)"), std::string(name) + "(@)"});
    }
    t.push_back({BoundFunction("ln(x)"), "log(@)"});
    t.push_back({BoundFunction("abs(x)"), "(@ >= 0) ? @ : -@"});
    t.push_back({BoundFunction("sign(x)"), "(@ < 0) ? -1.0 : (@ > 0) ? 1.0 : 0.0"});
    t.push_back({BoundFunction("rint(x)"), "floor(@ + 0.5)"});
    t.push_back({BoundFunction("-x"), "-@"});
    t.push_back({BoundFunction("+x"), "@"});
    return t;
  }();
  return table;
}

std::string Literal(double v) {
  if (std::isnan(v)) return "__builtin_nan(\"\")";
  if (std::isinf(v)) return v > 0 ? "__builtin_inf()" : "(-__builtin_inf())";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%a", v);
  return buffer;
}

// Index of the function address in *functions (added on first use).
int FunctionIndex(void* address, std::vector<void*>* functions) {
  const auto it = std::find(functions->begin(), functions->end(), address);
  if (it != functions->end()) return static_cast<int>(it - functions->begin());
  functions->push_back(address);
  return static_cast<int>(functions->size()) - 1;
}

// The body of `double f(const double* v, void* const* f)` evaluating the parser's bytecode, whose
// variables are bound to values[0, n); "" if a token is not translatable.
std::string NativeBody(const mu::Parser& p, const double* values, std::size_t n,
                       std::vector<void*>* functions) {
  const auto& inline_functions = InlineFunctions();
  if (p.GetNumResults() != 1) return "";
  const mu::ParserByteCode& code = p.GetByteCode();
  std::ostringstream out;
  int depth = 0, max_depth = 0;
  std::vector<int> branches;  // the depth at each open if (after its condition was taken)
  const auto slot = [](int i) { return "s" + std::to_string(i); };
  const auto variable = [&](const double* ptr, std::string* text) {
    if (ptr < values || ptr >= values + n) return false;
    *text = "v[" + std::to_string(ptr - values) + "]";
    return true;
  };
  const auto push = [&]() {
    max_depth = std::max(max_depth, ++depth);
    return slot(depth);
  };
  const mu::SToken* tok = code.GetBase();
  for (std::size_t i = 0; i < code.GetSize() && tok->Cmd != mu::cmEND; ++i, ++tok) {
    const std::string top = slot(depth), next = slot(depth + 1);
    std::string var;
    switch (tok->Cmd) {
      case mu::cmLE: case mu::cmGE: case mu::cmNEQ: case mu::cmEQ: case mu::cmLT: case mu::cmGT:
      case mu::cmLAND: case mu::cmLOR: {
        static const char* const ops[] = {"<=", ">=", "!=", "==", "<", ">"};
        const char* op = tok->Cmd == mu::cmLAND ? "&&" : tok->Cmd == mu::cmLOR ? "||" : ops[tok->Cmd];
        if (depth < 2) return "";
        --depth;
        const std::string a = slot(depth), b = slot(depth + 1);
        out << "  " << a << " = (" << a << " " << op << " " << b << ") ? 1.0 : 0.0;\n";
        break;
      }
      case mu::cmADD: case mu::cmSUB: case mu::cmMUL: case mu::cmDIV: {
        const char op = "+-*/"[tok->Cmd - mu::cmADD];
        if (depth < 2) return "";
        --depth;
        const std::string a = slot(depth), b = slot(depth + 1);
        out << "  " << a << " = " << a << " " << op << " " << b << ";\n";
        break;
      }
      case mu::cmPOW: {
        if (depth < 2) return "";
        --depth;
        const std::string a = slot(depth), b = slot(depth + 1);
        out << "  " << a << " = pow(" << a << ", " << b << ");\n";
        break;
      }
      case mu::cmIF:  // the condition is popped; a zero one takes the else branch
        if (depth < 1) return "";
        out << "  if (!(" << top << " == 0)) {\n";
        branches.push_back(--depth);
        break;
      case mu::cmELSE:
        if (branches.empty() || depth != branches.back() + 1) return "";
        out << "  } else {\n";
        depth = branches.back();
        break;
      case mu::cmENDIF:
        if (branches.empty() || depth != branches.back() + 1) return "";
        out << "  }\n";
        branches.pop_back();
        break;
      case mu::cmVAR:
        if (!variable(tok->Val.ptr, &var)) return "";
        out << "  " << push() << " = " << var << ";\n";
        break;
      case mu::cmVAL:
        out << "  " << push() << " = " << Literal(tok->Val.data2) << ";\n";
        break;
      case mu::cmVARPOW2: case mu::cmVARPOW3: case mu::cmVARPOW4: {
        if (!variable(tok->Val.ptr, &var)) return "";
        const int power = 2 + (tok->Cmd - mu::cmVARPOW2);
        std::string product = var;
        for (int k = 1; k < power; ++k) product = "(" + product + ") * " + var;
        out << "  " << push() << " = " << product << ";\n";
        break;
      }
      case mu::cmVARMUL:
        if (!variable(tok->Val.ptr, &var)) return "";
        out << "  " << push() << " = " << var << " * " << Literal(tok->Val.data) << " + "
            << Literal(tok->Val.data2) << ";\n";
        break;
      case mu::cmFUNC: {
        if (tok->Fun.cb._pUserData != nullptr) return "";
        void* address = reinterpret_cast<void*>(tok->Fun.cb._pRawFun);
        const int argc = tok->Fun.argc;
        if (depth < std::max(argc, -argc)) return "";
        const auto known = std::find_if(inline_functions.begin(), inline_functions.end(),
                                        [&](const InlineFunction& f) { return f.address == address; });
        if (argc == 1 && known != inline_functions.end()) {
          std::string call;
          for (char c : known->pattern) call += c == '@' ? top : std::string(1, c);
          out << "  " << top << " = " << call << ";\n";
        } else if (argc == 2 && address == reinterpret_cast<void*>(&Atan2)) {
          out << "  " << slot(depth - 1) << " = atan2(" << slot(depth - 1) << ", " << top << ");\n";
          --depth;
        } else if (argc >= 0 && argc <= 10) {
          depth -= argc - 1;
          if (argc == 0) max_depth = std::max(max_depth, depth);
          std::string args;
          for (int k = 0; k < argc; ++k) args += (k ? ", " : "") + slot(depth + k);
          out << "  " << slot(depth) << " = ((F" << argc << ")f[" << FunctionIndex(address, functions)
              << "])(" << args << ");\n";
        } else {  // variadic (sum, avg, min, max): the arguments as one array
          const int count = -argc;
          depth -= count - 1;
          std::string args;
          for (int k = 0; k < count; ++k) args += (k ? ", " : "") + slot(depth + k);
          out << "  { const double a[] = {" << args << "}; " << slot(depth) << " = ((FM)f["
              << FunctionIndex(address, functions) << "])(a, " << count << "); }\n";
        }
        break;
      }
      default:  // assignments, string and bulk functions, user operators: not generated
        return "";
    }
  }
  if (depth != 1 || !branches.empty() || tok->Cmd != mu::cmEND) return "";
  std::string locals = "  double";
  for (int k = 1; k <= max_depth; ++k) locals += (k > 1 ? ", " : " ") + slot(k);
  return locals + ";\n" + out.str() + "  return s1;\n";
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
  SMCTUNE_CHECK(native_ == nullptr);  // CompileNative comes after the last Add
  texts_.push_back(text);
  used_.push_back(std::move(used));
  return static_cast<int>(texts_.size()) - 1;
}

ExpressionProgram::Evaluator::Evaluator(const ExpressionProgram& program)
    : program_(program),
      values_(program.variables_.size(), std::nan("")),
      parsers_(std::make_unique<Parsers>()) {
  if (program.native()) return;  // the parsers would never run
  for (const auto& text : program.texts_) {
    auto p = std::make_unique<mu::Parser>();
    Configure(p.get(), program.variables_, values_.data());
    Compile(p.get(), text);  // checked when added: cannot throw here
    parsers_->parsers.push_back(std::move(p));
  }
}

ExpressionProgram::Evaluator::~Evaluator() = default;

double ExpressionProgram::Evaluator::Interpret(int expression) const {
  return parsers_->parsers[static_cast<std::size_t>(expression)]->Eval();
}

std::string ExpressionProgram::NativeSource() const {
  std::vector<void*> functions;
  std::string untranslatable;
  return GenerateNative(&functions, &untranslatable);
}

// Generated only on request (CompileNative, NativeSource), from a parser per expression bound
// to one array of variables, as the evaluators are.
std::string ExpressionProgram::GenerateNative(std::vector<void*>* functions,
                                              std::string* untranslatable) const {
  std::ostringstream out;
  out << "// Generated by smctune: " << texts_.size()
      << " muparser expressions as C++ (src/smctune/core/expression.cc).\n"
         "#include <math.h>\n"
         "typedef double (*F0)();\n";
  for (int k = 1; k <= 10; ++k) {
    out << "typedef double (*F" << k << ")(double";
    for (int j = 1; j < k; ++j) out << ", double";
    out << ");\n";
  }
  out << "typedef double (*FM)(const double*, int);\n";
  std::vector<double> values(variables_.size(), 0.0);
  for (std::size_t e = 0; e < texts_.size(); ++e) {
    mu::Parser p;
    Configure(&p, variables_, values.data());
    Compile(&p, texts_[e]);  // checked when added: cannot throw here
    const std::string body = NativeBody(p, values.data(), values.size(), functions);
    if (body.empty()) {
      *untranslatable = texts_[e];
      return "";
    }
    std::string text = texts_[e];  // as a comment: no line break or continuation
    for (char& c : text) c = (c == '\n' || c == '\r' || c == '\\') ? ' ' : c;
    out << "\n// " << text << "\nstatic double e" << e
        << "(const double* v, void* const* f) {\n  (void)f;\n" << body << "}\n";
  }
  out << "\nextern \"C\" double (*const smctune_expressions[])(const double*, void* const*) = {";
  for (std::size_t e = 0; e < texts_.size(); ++e) out << (e ? ", " : "") << "e" << e;
  if (texts_.empty()) out << "0";
  out << "};\nextern \"C\" const int smctune_expression_count = " << texts_.size() << ";\n";
  return out.str();
}

bool ExpressionProgram::CompileNative(const NativeCodeOptions& options, std::string* why) {
  if (native_ != nullptr) return true;
  std::vector<void*> functions;
  std::string untranslatable;
  const std::string source = GenerateNative(&functions, &untranslatable);
  if (source.empty()) {
    *why = "the expression '" + untranslatable + "' uses a construct native code does not translate";
    return false;
  }
  auto library = NativeLibrary::Load(source, options, why);
  if (library == nullptr) return false;
  const auto* count = static_cast<const int*>(library->Symbol("smctune_expression_count"));
  const auto* table = static_cast<const NativeFunction*>(library->Symbol("smctune_expressions"));
  if (count == nullptr || table == nullptr || *count != num_expressions()) {
    *why = library->path() + " is not a library of this program";
    return false;
  }
  native_functions_ = std::move(functions);
  native_library_ = std::move(library);
  native_ = table;
  return true;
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
