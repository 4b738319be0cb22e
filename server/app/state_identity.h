// What a state folder's map was made from: the source, the pose source and the mapping
// section, recorded in DIR/identity.json when the folder is first used. A restart with
// another source or mapping configuration is refused, since the stored map and its resume
// position belong to the first (a `two_level` state would resume "at frame 776" of any
// other replay). The source `none` serves any folder's map.
#pragma once

#include <string>

#include "app/app_config.h"
#include "core/status.h"

namespace flatland::app {

// OK when `dir` is new or was made with `config`'s source and mapping settings (recording
// them if the folder has none yet); FailedPrecondition naming what differs otherwise.
Status checkStateIdentity(const std::string& dir, const AppConfig& config);

}  // namespace flatland::app
