#include "core/thread_priority.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/log.h"

namespace flatland {

void lowerThisThreadPriority(int nice, std::string_view thread_name) {
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), nice) != 0)
    log::warn("{} keeps the normal priority: {}", thread_name, std::strerror(errno));
}

}  // namespace flatland
