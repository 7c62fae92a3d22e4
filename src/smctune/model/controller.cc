#include "smctune/model/controller.h"

#include <array>
#include <cmath>

#include "smctune/core/config_error.h"

namespace smctune {

Violations Controller::ValidateGains(const Gains& gains, const std::string& section) const {
  Violations v;
  const auto& specs = gain_specs();
  if (gains.size() != static_cast<Eigen::Index>(specs.size())) {
    v.AddMessage(section + ": expected " + std::to_string(specs.size()) + " gains, got " +
                 std::to_string(gains.size()));
    return v;
  }
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const auto& s = specs[i];
    const std::string key = section + "." + s.name;
    const double value = gains[static_cast<Eigen::Index>(i)];
    const bool ok = std::isfinite(value) && (s.lower_open ? value > s.lower : value >= s.lower) &&
                    (s.upper_open ? value < s.upper : value <= s.upper);
    if (!ok) {
      std::string rule = IntervalRule(key, s.lower, s.upper, s.lower_open, s.upper_open);
      if (!s.rule_note.empty()) rule += " (" + s.rule_note + ")";
      v.Add(key, value, rule);
    }
  }
  return v;
}

void Controller::CalcInternalDerivatives(const LawPoint& point, const double* gains,
                                          double* zdot) const {
  CalcLaw(point, gains, zdot);
}

namespace {

constexpr int kMaxShorthandOrder = 16;

LawPoint ShorthandPoint(const Controller& law, const double* e, const double* z,
                        std::array<double, kMaxShorthandOrder + 1>& yd) {
  SMCTUNE_CHECK(law.order() <= kMaxShorthandOrder);
  LawPoint point;
  point.e = e;
  point.yd = yd.data();
  point.z = z;
  return point;
}

}  // namespace

LawOutput Controller::CalcLaw(const double* e, double yd_n, const double* z, const double* gains,
                              double* zdot) const {
  std::array<double, kMaxShorthandOrder + 1> yd{};
  yd[static_cast<std::size_t>(order())] = yd_n;
  return CalcLaw(ShorthandPoint(*this, e, z, yd), gains, zdot);
}

void Controller::CalcInternalDerivatives(const double* e, const double* z, const double* gains,
                                          double* zdot) const {
  std::array<double, kMaxShorthandOrder + 1> yd{};
  CalcInternalDerivatives(ShorthandPoint(*this, e, z, yd), gains, zdot);
}

}  // namespace smctune
