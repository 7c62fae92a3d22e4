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
  // Builds the law for chain order n; throws ConfigError if the order is unsupported.
  std::unique_ptr<Controller> (*make)(int order, const ControllerOptions& options,
                                      const std::string& output_unit);
};

const std::vector<ControllerEntry>& ControllerTable();
std::vector<std::string> ControllerNames();
// Throws ConfigError naming `key` and listing the valid names.
const ControllerEntry& FindController(std::string_view name, const std::string& key);

}  // namespace smctune
