#include "smctune/report/trajectory_csv.h"

#include <charconv>

#include "smctune/objective/metrics.h"

namespace smctune {
std::string PerSecondUnit(const std::string& unit, int exponent) {
  if (exponent == 0) return unit;
  if (exponent < 0) return unit + "*s" + (exponent < -1 ? "^" + std::to_string(-exponent) : "");
  return unit + "/s" + (exponent > 1 ? "^" + std::to_string(exponent) : "");
}

std::string UnitSuffix(const std::string& unit) {
  if (unit.empty() || unit == "1") return "";
  std::string out;
  for (char c : unit) {
    if (c == '/') {
      out += "_per_";
    } else if (c == '*') {
      out += '_';
    } else if (c != '^' && c != '(' && c != ')') {
      out += c;
    }
  }
  return out;
}

std::string ColumnName(const SignalInfo& signal) {
  const std::string suffix = UnitSuffix(signal.unit);
  return suffix.empty() ? signal.name : signal.name + "_" + suffix;
}

std::vector<std::string> TrajectoryColumns(const Plant& plant, const Controller& controller) {
  const auto& shape = plant.shape();
  std::vector<std::string> columns = {"t_s"};
  for (const auto& s : shape.states) columns.push_back(ColumnName(s));
  for (const auto& y : shape.outputs) {
    for (int m = 0; m < controller.num_internal_states(); ++m) {
      columns.push_back(ColumnName(
          {"z" + std::to_string(m + 1) + "_" + y.name,
           PerSecondUnit(y.unit, controller.internal_state_time_exponent(m))}));
    }
  }
  for (const auto& y : shape.outputs) columns.push_back(ColumnName({y.name + "_ref", y.unit}));
  for (const auto& y : shape.outputs) {
    for (int k = 0; k < plant.chain_order(); ++k) columns.push_back(ColumnName(ErrorSignal(y, k)));
  }
  for (const auto& u : shape.inputs) columns.push_back(ColumnName(u));
  for (const auto& u : shape.inputs) columns.push_back(ColumnName({u.name + "_cmd", u.unit}));
  for (const auto& y : shape.outputs) {
    columns.push_back(
        ColumnName({"sliding_" + y.name, PerSecondUnit(y.unit, controller.sliding_time_exponent())}));
  }
  return columns;
}

std::string TrajectoryCsv(const Trajectory& t, const Plant& plant, const Controller& controller) {
  std::string out;
  const auto columns = TrajectoryColumns(plant, controller);
  for (std::size_t i = 0; i < columns.size(); ++i) out += (i ? "," : "") + columns[i];
  out += '\n';
  // std::to_chars is several times faster than printf-style formatting; 10 significant digits.
  char buffer[32];
  auto append = [&](double v, bool first) {
    if (!first) out += ',';
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), v, std::chars_format::general, 10);
    out.append(buffer, result.ptr);
  };
  out.reserve(out.size() + static_cast<std::size_t>(t.num_samples()) * columns.size() * 14);
  for (Eigen::Index k = 0; k < t.num_samples(); ++k) {
    append(t.time[k], true);
    for (Eigen::Index c = 0; c < t.states.cols(); ++c) append(t.states(k, c), false);
    for (Eigen::Index c = 0; c < t.reference.cols(); ++c) append(t.reference(k, c), false);
    for (Eigen::Index c = 0; c < t.errors.cols(); ++c) append(t.errors(k, c), false);
    for (Eigen::Index c = 0; c < t.inputs.cols(); ++c) append(t.inputs(k, c), false);
    for (Eigen::Index c = 0; c < t.commands.cols(); ++c) append(t.commands(k, c), false);
    for (Eigen::Index c = 0; c < t.sliding.cols(); ++c) append(t.sliding(k, c), false);
    out += '\n';
  }
  return out;
}

}  // namespace smctune
