// Conformance suite run for every controller of the table and every chain order it supports
// (the counterpart of tests/problems/plant_conformance_test.cc). A new entry of ControllerTable()
// is picked up automatically: the (name, order) pairs are generated from the table.
//
// Every comparison is exact: the claims tested here (admissibility, finiteness, determinism) are
// exact, so no tolerance is needed anywhere in this file.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "smctune/controllers/controller_options.h"
#include "smctune/controllers/controller_table.h"
#include "smctune/core/config_error.h"
#include "smctune/model/controller.h"

namespace smctune {
namespace {

using ::testing::StartsWith;

// Orders 2 and 3 are the chain orders of the shipped plants (robot: 2, hydraulic axis and DC
// motor: 3; `smctune list` builds every law for both without catching), so every controller must
// support them. Higher orders are probed up to kMaxProbedOrder (the order contract) and tested
// wherever make() succeeds up to kMaxTestedOrder (past intsmc's limit of 8; the PID has none).
constexpr int kMaxProbedOrder = 32;
constexpr int kMaxTestedOrder = 9;
const char* const kOutputUnit = "m";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// Written one past the last zdot entry: a law must not write beyond num_internal_states().
constexpr double kSentinel = -7.25;

struct LawParam {
  std::string name;
  int order = 0;
  int channels = 1;  // 2: a law with per-channel gains (the PID) must index its own block
};

std::string ParamName(const LawParam& p) {
  return p.name + "_order" + std::to_string(p.order) +
         (p.channels > 1 ? "_channels" + std::to_string(p.channels) : "");
}

// `channels` channels named y1, y2, ... in kOutputUnit, driven by inputs in "V".
LawContext Context(int order, int channels, const std::string& unit) {
  LawContext context;
  context.order = order;
  for (int c = 1; c <= channels; ++c) {
    context.outputs.push_back({channels > 1 ? "y" + std::to_string(c) : "y", unit});
    context.inputs.push_back({channels > 1 ? "u" + std::to_string(c) : "u", "V"});
  }
  return context;
}
void PrintTo(const LawParam& p, std::ostream* os) { *os << ParamName(p); }

std::vector<LawParam> AllLaws() {
  std::vector<LawParam> laws;
  for (const auto& entry : ControllerTable()) {
    for (int order = 2; order <= kMaxTestedOrder; ++order) {
      bool include = order <= 3;  // required: SetUp reports it if make() refuses
      try {
        include = entry.make(Context(order, 1, kOutputUnit), ControllerOptions{}) != nullptr ||
                  include;
      } catch (...) {
        // Unsupported (ControllerOrderContract checks that the exception is a ConfigError).
      }
      if (include) laws.push_back({std::string(entry.name), order});
      if (include && order <= 3) laws.push_back({std::string(entry.name), order, 2});
    }
  }
  return laws;
}

std::uint64_t Bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

bool IsIdentifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

// The centre of a search range: the geometric mean for log-scale gains.
double SearchMidpoint(const GainSpec& s) {
  return s.log_scale ? std::sqrt(s.search_lower * s.search_upper)
                     : 0.5 * (s.search_lower + s.search_upper);
}

// Uniform inside the search range (uniform in log for log-scale gains), as the tuner samples.
Gains RandomGains(const Controller& law, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0, 1);
  Gains g(law.num_gains());
  for (int i = 0; i < law.num_gains(); ++i) {
    const GainSpec& s = law.gain_specs()[static_cast<std::size_t>(i)];
    const double u = unit(rng);
    g[i] = s.log_scale ? std::exp(std::log(s.search_lower) +
                                  u * (std::log(s.search_upper) - std::log(s.search_lower)))
                       : s.search_lower + u * (s.search_upper - s.search_lower);
  }
  return g;
}

// One component of an error chain or internal state: exactly 0 with probability 0.2 (the
// fractional powers |x|^(a-1) jump at 0, docs/accuracy.md; regulation starts at e' = e'' = z = 0),
// a tiny
// +-1e-12..2e-12 with probability 0.1 (where |x|^(a-1) already is ~0.97 for a = 1.001), else
// uniform in [-1, 1].
double RandomComponent(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0, 1), symmetric(-1, 1);
  const double r = unit(rng);
  if (r < 0.2) return 0.0;
  if (r < 0.3) return (symmetric(rng) < 0 ? -1e-12 : 1e-12) * (1 + unit(rng));
  return symmetric(rng);
}

struct LawInput {
  int channel = 0;
  std::vector<double> e, z;
  std::vector<double> yd;  // order + 1 entries
  double input_lower = -kInf, input_upper = kInf;
  Gains gains;
};

// A random channel of `channels`; half of the points with a finite input range around 0 (which
// a law that commands u, the PID, must respect in its anti-windup).
LawInput RandomInput(const Controller& law, int channels, std::mt19937& rng) {
  LawInput in;
  std::uniform_real_distribution<double> unit(0, 1);
  in.channel = std::uniform_int_distribution<int>(0, channels - 1)(rng);
  for (int k = 0; k < law.order(); ++k) in.e.push_back(RandomComponent(rng));
  for (int k = 0; k < law.num_internal_states(); ++k) in.z.push_back(RandomComponent(rng));
  for (int k = 0; k <= law.order(); ++k) {
    in.yd.push_back(std::uniform_real_distribution<double>(-1, 1)(rng));
  }
  if (unit(rng) < 0.5) {
    in.input_lower = -10 * unit(rng);
    in.input_upper = 10 * unit(rng);
  }
  in.gains = RandomGains(law, rng);
  return in;
}

std::string Describe(const LawInput& in) {
  std::ostringstream os;
  os.precision(17);
  os << "channel " << in.channel << ", e = [";
  for (double v : in.e) os << " " << v;
  os << " ], z = [";
  for (double v : in.z) os << " " << v;
  os << " ], yd = [";
  for (double v : in.yd) os << " " << v;
  os << " ], input range [" << in.input_lower << ", " << in.input_upper << "], gains = [ "
     << in.gains.transpose() << " ]";
  return os.str();
}

struct LawResult {
  double nu = 0, sliding = 0;
  std::vector<double> zdot;  // num_internal_states() entries, then the sentinel
};

LawPoint PointOf(const LawInput& in, const std::vector<double>& z) {
  LawPoint point;
  point.channel = in.channel;
  point.e = in.e.data();
  point.yd = in.yd.data();
  point.z = z.data();
  point.input_lower = in.input_lower;
  point.input_upper = in.input_upper;
  return point;
}

// Calls the law with zdot poisoned by NaN (followed by kSentinel).
LawResult Evaluate(const Controller& law, const LawInput& in) {
  LawResult r;
  r.zdot.assign(static_cast<std::size_t>(law.num_internal_states()), kNaN);
  r.zdot.push_back(kSentinel);
  std::vector<double> z = in.z;
  z.push_back(kSentinel);  // so that z.data() is never null
  const LawOutput out = law.CalcLaw(PointOf(in, z), in.gains.data(), r.zdot.data());
  r.nu = out.nu;
  r.sliding = out.sliding;
  return r;
}

bool BitIdentical(const LawResult& a, const LawResult& b) {
  if (Bits(a.nu) != Bits(b.nu) || Bits(a.sliding) != Bits(b.sliding)) return false;
  if (a.zdot.size() != b.zdot.size()) return false;
  for (std::size_t i = 0; i < a.zdot.size(); ++i) {
    if (Bits(a.zdot[i]) != Bits(b.zdot[i])) return false;
  }
  return true;
}

class ControllerConformance : public ::testing::TestWithParam<LawParam> {
 protected:
  void SetUp() override {
    entry_ = &FindController(GetParam().name, "controller.name");
    try {
      law_ = entry_->make(Context(GetParam().order, channels(), kOutputUnit), ControllerOptions{});
    } catch (const std::exception& ex) {
      FAIL() << ParamName(GetParam()) << ": make() threw: " << ex.what();
    }
    ASSERT_NE(law_, nullptr);
  }
  const Controller& law() const { return *law_; }
  int channels() const { return GetParam().channels; }

  const ControllerEntry* entry_ = nullptr;
  std::unique_ptr<Controller> law_;
};

// 1. Gain counts and specs.
TEST_P(ControllerConformance, GainSpecsAreWellFormed) {
  const Controller& c = law();
  EXPECT_EQ(c.name(), entry_->name);
  EXPECT_EQ(c.order(), GetParam().order);
  EXPECT_GE(c.num_internal_states(), 0);
  const auto& specs = c.gain_specs();
  EXPECT_GT(c.num_gains(), 0);
  EXPECT_EQ(static_cast<std::size_t>(c.num_gains()), specs.size());
  std::set<std::string> names;
  for (const GainSpec& s : specs) {
    SCOPED_TRACE("gain " + s.name);
    EXPECT_TRUE(IsIdentifier(s.name));  // a config key "controller.<name>"
    EXPECT_TRUE(names.insert(s.name).second) << "duplicate gain name";
    EXPECT_FALSE(s.unit.empty());
    EXPECT_FALSE(s.description.empty());
    // Admissible range: a non-empty interval (NaN bounds fail these comparisons).
    EXPECT_LT(s.lower, s.upper);
    // Search range: finite (the global optimizers need finite bounds), non-empty, and inside the
    // admissible range, touching it only at a closed end.
    EXPECT_TRUE(std::isfinite(s.search_lower) && std::isfinite(s.search_upper));
    EXPECT_LT(s.search_lower, s.search_upper);
    if (s.lower_open) {
      EXPECT_GT(s.search_lower, s.lower);
    } else {
      EXPECT_GE(s.search_lower, s.lower);
    }
    if (s.upper_open) {
      EXPECT_LT(s.search_upper, s.upper);
    } else {
      EXPECT_LE(s.search_upper, s.upper);
    }
    if (s.log_scale) {
      EXPECT_GT(s.search_lower, 0) << "log scale needs a positive search range";
    }
  }
}

// 2. ValidateGains: the search-range centre is admissible; each finite bound is enforced exactly
// where the spec puts it (open: the bound itself is rejected; closed: the next double outward is).
TEST_P(ControllerConformance, ValidateGainsEnforcesEachAdmissibleBound) {
  const Controller& c = law();
  const auto& specs = c.gain_specs();
  Gains mid(c.num_gains());
  for (int i = 0; i < c.num_gains(); ++i) {
    mid[i] = SearchMidpoint(specs[static_cast<std::size_t>(i)]);
  }
  EXPECT_THAT(c.ValidateGains(mid, "controller").messages(), ::testing::IsEmpty());

  int bounds_checked = 0;
  const auto expect_single_violation = [&](int i, double value, const char* what) {
    Gains g = mid;
    g[i] = value;
    const std::string prefix = "controller." + specs[static_cast<std::size_t>(i)].name + " = ";
    const auto messages = c.ValidateGains(g, "controller").messages();
    ASSERT_EQ(messages.size(), 1u) << what << " " << value;
    EXPECT_THAT(messages[0], StartsWith(prefix)) << what;
  };
  const auto expect_admissible = [&](int i, double value, const char* what) {
    Gains g = mid;
    g[i] = value;
    EXPECT_THAT(c.ValidateGains(g, "controller").messages(), ::testing::IsEmpty())
        << what << " " << value;
  };
  for (int i = 0; i < c.num_gains(); ++i) {
    const GainSpec& s = specs[static_cast<std::size_t>(i)];
    SCOPED_TRACE("gain " + s.name);
    if (std::isfinite(s.lower)) {
      const double outside = s.lower_open ? s.lower : std::nextafter(s.lower, -kInf);
      const double inside = s.lower_open ? std::nextafter(s.lower, kInf) : s.lower;
      expect_single_violation(i, outside, "just below the lower bound");
      expect_admissible(i, inside, "at or just above the lower bound");
      ++bounds_checked;
    }
    if (std::isfinite(s.upper)) {
      const double outside = s.upper_open ? s.upper : std::nextafter(s.upper, kInf);
      const double inside = s.upper_open ? std::nextafter(s.upper, -kInf) : s.upper;
      expect_single_violation(i, outside, "just above the upper bound");
      expect_admissible(i, inside, "at or just below the upper bound");
      ++bounds_checked;
    }
    // A non-finite gain is never admissible.
    expect_single_violation(i, kNaN, "NaN");
  }
  EXPECT_GT(bounds_checked, 0);  // every law has at least one finite bound (gains > 0)

  // A gain vector of the wrong length is one violation naming the section.
  Gains longer(c.num_gains() + 1);
  longer << mid, 1.0;
  const auto messages = c.ValidateGains(longer, "controller").messages();
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_THAT(messages[0], StartsWith("controller: "));
}

// 3. The law is finite everywhere inside the search ranges, including exactly-zero error
// components. With the default ControllerOptions no case has to be excluded: the INTSMC's
// published surface (n >= 3) divides by |e^(n-1)|^(alpha1-1) but the default guard eps_s = 1e-9
// bounds the factor (it is singular only with singularity_guard = 0, intsmc_test covers that);
// its non-singular form (n = 2) has a denominator >= 1; the NTSMC uses positive powers only.
TEST_P(ControllerConformance, LawIsFiniteAndWritesEveryInternalRate) {
  const Controller& c = law();
  const int n = c.order(), k = c.num_internal_states();
  std::mt19937 rng(20240611);
  std::vector<int> zero_count(static_cast<std::size_t>(n), 0);
  for (int trial = 0; trial < 200; ++trial) {
    LawInput in = RandomInput(c, channels(), rng);
    if (trial == 0) {  // at rest on the reference: e = 0, z = 0 (the regulation start)
      std::fill(in.e.begin(), in.e.end(), 0.0);
      std::fill(in.z.begin(), in.z.end(), 0.0);
    } else if (trial <= n) {
      in.e[static_cast<std::size_t>(trial - 1)] = 0.0;  // each component zero at least once
    }
    for (std::size_t j = 0; j < in.e.size(); ++j) zero_count[j] += in.e[j] == 0.0;
    ASSERT_THAT(c.ValidateGains(in.gains, "controller").messages(), ::testing::IsEmpty());
    const LawResult r = Evaluate(c, in);
    SCOPED_TRACE("trial " + std::to_string(trial) + ": " + Describe(in));
    EXPECT_TRUE(std::isfinite(r.nu)) << "nu = " << r.nu;
    EXPECT_TRUE(std::isfinite(r.sliding)) << "sliding = " << r.sliding;
    for (int j = 0; j < k; ++j) {
      // Poisoned with NaN: finite means written, and written with a finite rate.
      EXPECT_TRUE(std::isfinite(r.zdot[static_cast<std::size_t>(j)])) << "zdot[" << j << "]";
    }
    EXPECT_EQ(Bits(r.zdot[static_cast<std::size_t>(k)]), Bits(kSentinel)) << "wrote past zdot";
  }
  // The generator really exercises the singular-ish point (expected ~40 of 200 per component).
  for (std::size_t j = 0; j < zero_count.size(); ++j) {
    EXPECT_GE(zero_count[j], 10) << "e[" << j << "]";
  }
}

// 4. Re-entrancy and immutability: the law is a pure function of its arguments.
TEST_P(ControllerConformance, LawIsDeterministicReentrantAndThreadSafe) {
  const Controller& c = law();
  std::mt19937 rng(4242);
  constexpr int kCases = 64;
  std::vector<LawInput> inputs, distractors;
  for (int i = 0; i < kCases; ++i) inputs.push_back(RandomInput(c, channels(), rng));
  for (int i = 0; i < kCases; ++i) distractors.push_back(RandomInput(c, channels(), rng));
  const std::vector<GainSpec> specs_before = c.gain_specs();

  std::vector<LawResult> serial;
  for (const auto& in : inputs) serial.push_back(Evaluate(c, in));

  // The same calls again, in the same order.
  for (int i = 0; i < kCases; ++i) {
    EXPECT_TRUE(BitIdentical(Evaluate(c, inputs[i]), serial[i])) << "repeat, case " << i;
  }
  // In reverse order, each call preceded by other inputs on the same object and by a call on a
  // differently configured instance (no state shared through statics).
  ControllerOptions other;
  other.smoothing_width = 0.37;
  other.singularity_guard = 1e-6;
  other.surface = IntsmcSurface::kNonsingular;
  other.derivative_filter = 0.37;
  const auto other_law = entry_->make(Context(c.order(), channels(), "rad"), other);
  for (int i = kCases - 1; i >= 0; --i) {
    Evaluate(c, distractors[i]);
    Evaluate(*other_law, inputs[i]);
    EXPECT_TRUE(BitIdentical(Evaluate(c, inputs[i]), serial[i])) << "interleaved, case " << i;
  }
  // A second instance built with the same arguments.
  const auto twin = entry_->make(Context(c.order(), channels(), kOutputUnit), ControllerOptions{});
  for (int i = 0; i < kCases; ++i) {
    EXPECT_TRUE(BitIdentical(Evaluate(*twin, inputs[i]), serial[i])) << "twin, case " << i;
  }
  // Two threads on the same const object, one forward and one backward, several passes each,
  // released together. Results are collected and compared on the main thread.
  constexpr int kPasses = 20;
  std::atomic<bool> go{false};
  std::vector<std::vector<LawResult>> results(2, std::vector<LawResult>(kPasses * kCases));
  const auto worker = [&](int t) {
    while (!go.load()) std::this_thread::yield();
    for (int pass = 0; pass < kPasses; ++pass) {
      for (int j = 0; j < kCases; ++j) {
        const int i = t == 0 ? j : kCases - 1 - j;
        results[static_cast<std::size_t>(t)][static_cast<std::size_t>(pass * kCases + i)] =
            Evaluate(c, inputs[static_cast<std::size_t>(i)]);
      }
    }
  };
  std::thread first(worker, 0), second(worker, 1);
  go = true;
  first.join();
  second.join();
  for (int t = 0; t < 2; ++t) {
    int mismatches = 0;
    for (int pass = 0; pass < kPasses; ++pass) {
      for (int i = 0; i < kCases; ++i) {
        mismatches += !BitIdentical(
            results[static_cast<std::size_t>(t)][static_cast<std::size_t>(pass * kCases + i)],
            serial[static_cast<std::size_t>(i)]);
      }
    }
    EXPECT_EQ(mismatches, 0) << "thread " << t;
  }
  // Evaluating did not change the law's declared interface.
  ASSERT_EQ(c.gain_specs().size(), specs_before.size());
  for (std::size_t i = 0; i < specs_before.size(); ++i) {
    const GainSpec &a = c.gain_specs()[i], &b = specs_before[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.unit, b.unit);
    EXPECT_EQ(Bits(a.lower), Bits(b.lower));
    EXPECT_EQ(Bits(a.upper), Bits(b.upper));
    EXPECT_EQ(Bits(a.search_lower), Bits(b.search_lower));
    EXPECT_EQ(Bits(a.search_upper), Bits(b.search_upper));
  }
}

// 4b. The held-input right-hand side calls CalcInternalDerivatives instead of CalcLaw; a run's
// trajectory is the same only if it writes CalcLaw's zdot bit for bit (including at e = 0, with
// either surface and guard) and nothing past num_internal_states().
TEST_P(ControllerConformance, InternalDerivativesAreTheLawsBitForBit) {
  ControllerOptions other;
  other.smoothing_width = 0.37;
  other.singularity_guard = 1e-6;
  other.surface = IntsmcSurface::kNonsingular;
  other.derivative_filter = 0.37;
  const auto other_law = entry_->make(Context(law().order(), channels(), kOutputUnit), other);
  for (const Controller* c : std::vector<const Controller*>{&law(), other_law.get()}) {
    std::mt19937 rng(777);
    const auto k = static_cast<std::size_t>(c->num_internal_states());
    for (int trial = 0; trial < 200; ++trial) {
      LawInput in = RandomInput(*c, channels(), rng);
      if (trial == 0) std::fill(in.e.begin(), in.e.end(), 0.0);
      const LawResult full = Evaluate(*c, in);
      std::vector<double> zdot(k, kNaN);
      zdot.push_back(kSentinel);
      std::vector<double> z = in.z;
      z.push_back(kSentinel);
      c->CalcInternalDerivatives(PointOf(in, z), in.gains.data(), zdot.data());
      SCOPED_TRACE("trial " + std::to_string(trial) + ": " + Describe(in));
      for (std::size_t j = 0; j <= k; ++j) {
        EXPECT_EQ(Bits(zdot[j]), Bits(full.zdot[j])) << "zdot[" << j << "]";
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(All, ControllerConformance, ::testing::ValuesIn(AllLaws()),
                         [](const auto& param_info) { return ParamName(param_info.param); });

// 5. Chain orders. controller_table.h documents make() as "throws ConfigError if the order is
// unsupported"; the CLI relies on exactly that type (it skips laws that throw ConfigError for a
// plant's order, and reports ConfigError to the user). Which orders a law supports is its own
// business, except: orders < 2 are never supported (a Plant's chain order is >= 2, plant.cc, and
// every law's surface needs e'), and 2 and 3 always are (the shipped plants).
class ControllerOrderContract : public ::testing::TestWithParam<std::string> {
 protected:
  const ControllerEntry& entry() const { return FindController(GetParam(), "controller.name"); }
};

TEST_P(ControllerOrderContract, OrdersBelowTwoThrowConfigError) {
  for (int order : {1, 0, -1}) {
    EXPECT_THROW(entry().make(Context(order, 1, kOutputUnit), ControllerOptions{}), ConfigError)
        << "order " << order;
  }
}

TEST_P(ControllerOrderContract, ShippedPlantOrdersAreSupported) {
  for (int order : {2, 3}) {
    EXPECT_NO_THROW(entry().make(Context(order, 1, kOutputUnit), ControllerOptions{}))
        << "order " << order;
  }
}

TEST_P(ControllerOrderContract, EveryOrderBuildsOrThrowsConfigError) {
  int unsupported_above_three = 0;
  for (int order = -1; order <= kMaxProbedOrder; ++order) {
    try {
      const auto law = entry().make(Context(order, 1, kOutputUnit), ControllerOptions{});
      ASSERT_NE(law, nullptr) << "order " << order;
      EXPECT_EQ(law->order(), order);
      // The supported orders are one interval [2, max]: no order is skipped.
      EXPECT_EQ(unsupported_above_three, 0) << "order " << order << " builds after a gap";
    } catch (const ConfigError&) {
      unsupported_above_three += order > 3;
    } catch (const std::exception& ex) {
      ADD_FAILURE() << "order " << order << ": not a ConfigError: " << ex.what();
    } catch (...) {
      ADD_FAILURE() << "order " << order << ": not a std::exception";
    }
  }
  // A law with an upper order limit (ntsmc, smc_bl, sta: 3; intsmc: 8) refuses every order above it; the PID
  // has none (it uses e and e' only).
}

INSTANTIATE_TEST_SUITE_P(All, ControllerOrderContract, ::testing::ValuesIn(ControllerNames()),
                         [](const auto& param_info) { return param_info.param; });

}  // namespace
}  // namespace smctune
