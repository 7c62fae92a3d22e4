#pragma once
// The shipped configs and plant files, found by name: `smctune tune robot_2dof` and
// LoadTuneConfig("duffing", ...) work from any folder once smctune is installed.
//
// A name that is not an existing file and has no folder in it is looked up, in this order, in
// ./configs (./problems), then under each data folder: $SMCTUNE_DATA_DIR, the installed
// <prefix>/share/smctune (found next to the running executable, then at the install prefix the
// build was configured with), and the source tree the build came from. Configs are tried as
// NAME, NAME.tune.ini and NAME.ini; plant files as NAME and NAME.plant.ini. A relative path
// under configs/ (problems/) that does not exist from here, such as
// "configs/robot_2dof_intsmc_tracking.ini", is the data folders' file of that path.

#include <string>
#include <vector>

namespace smctune {

// The data folders that exist, in lookup order (each holds configs/ and problems/).
std::vector<std::string> DataDirs();

// `given` itself if it is an existing file; else the first match of the lookup above (a path
// with a folder other than configs/ or problems/ is not looked up); else `given` (so that reading it reports the missing file as given).
std::string ResolveConfigPath(const std::string& given);
std::string ResolvePlantFilePath(const std::string& given);

// Every plant file (*.plant.ini) of ./problems and of the data folders, the first of each file
// name in lookup order, sorted by file name.
std::vector<std::string> FindPlantFiles();

}  // namespace smctune
