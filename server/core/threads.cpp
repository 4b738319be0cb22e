#include "core/threads.h"

#include <pthread.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "core/log.h"

namespace flatland {

void lowerThisThreadPriority(int nice, std::string_view thread_name) {
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), nice) != 0)
    log::warn("{} keeps the normal priority: {}", thread_name, std::strerror(errno));
}

void nameThisThread(std::string_view name) {
  pthread_setname_np(pthread_self(), std::string(name.substr(0, 15)).c_str());
}

}  // namespace flatland
