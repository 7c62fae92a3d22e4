#pragma once
// The one explicit, sorted table of controllers (the extension point for new laws).

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "smctune/controllers/controller_options.h"
#include "smctune/model/controller.h"

namespace smctune {

struct ControllerEntry {
  std::string_view name;     // stable config name, lower_snake
  std::string_view summary;  // one line
  // Builds the law for the context's chain order and channels; throws ConfigError if the order
  // is unsupported.
  std::unique_ptr<Controller> (*make)(const LawContext& context, const ControllerOptions& options);
};

const std::vector<ControllerEntry>& ControllerTable();
std::vector<std::string> ControllerNames();
// A context of one channel with generic signal names (y, u): for listings and tests that need a
// law of a given order but no plant.
LawContext GenericLawContext(int order, const std::string& output_unit = "y");
// Throws ConfigError naming `key` and listing the valid names.
const ControllerEntry& FindController(std::string_view name, const std::string& key);

}  // namespace smctune
