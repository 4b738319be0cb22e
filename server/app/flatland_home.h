// Where flatland-server and flatland-eval find the files a relative path names (the
// configuration, synthetic worlds, robot profiles, the built UI) when it is not in the
// working folder: the Flatland home. That is $FLATLAND_HOME when set, else
// <prefix>/share/flatland beside an installed binary (<prefix>/bin), else the source tree
// the binary was built from. So the server runs from any folder, installed or not.
#pragma once

#include <string>

#include "app/app_config.h"

namespace flatland::app {

std::string flatlandHome();

// `path` when it is absolute or exists from the working folder, else the same path under
// flatlandHome() (returned whether or not it exists there, so errors name it).
std::string resolveDataPath(const std::string& path);

// resolveDataPath on the configuration's paths: source.worlds_dir, planning.robot_profile,
// service.static_dir.
void resolveDataPaths(AppConfig& config);

}  // namespace flatland::app
