#!/usr/bin/env bash
# The layout and dependency rules of docs/design.md, checked on the source tree:
# - a module includes only the modules below it (the table here is the one in the design);
# - a module never includes another module's internal/ headers;
# - public headers (not internal/) of server/ stay free of third-party types: no PCL, OpenCV,
#   OMPL, Draco, Ceres or Beast, and protobuf only in the wire modules (protocol, streaming,
#   service, relay).
# Prints every breach with file and line, exits 1 if there is any.
set -uo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root" || exit 2

declare -A allowed=(
  [core]=""
  [sensors]="core"
  [stereo]="core sensors"
  [odometry]="core sensors stereo"
  [mapping]="core proto"
  [planning]="core"
  [protocol]="core proto"
  [streaming]="core mapping planning protocol proto"
  [evaluation]="core sensors stereo odometry mapping planning app"
  [service]="core planning protocol streaming proto"
  [relay]="core planning protocol streaming service proto"
  [app]="core sensors stereo odometry mapping planning protocol streaming service relay proto"
)
modules="${!allowed[*]}"
bad=0
breach() { echo "layout: $*"; bad=1; }

for module in $modules; do
  [ -d "server/$module" ] || continue
  while IFS=: read -r file line text; do
    target=$(sed -E 's/.*#include "([^"]+)".*/\1/' <<<"$text")
    dep=${target%%/*}
    [ "$dep" = "flatland" ] && dep=proto  # generated protobuf: flatland/v1/*.pb.h
    [[ " $modules proto " == *" $dep "* ]] || continue
    if [ "$dep" != "$module" ] && [[ " ${allowed[$module]} " != *" $dep "* ]]; then
      breach "$file:$line: $module must not include $target (allowed: ${allowed[$module]:-none})"
    fi
    if [ "$dep" != "$module" ] && [[ "$target" == */internal/* ]]; then
      breach "$file:$line: $target is internal to $dep"
    fi
  done < <(grep -rnE '^#include "' "server/$module" --include='*.h' --include='*.cpp')
done

while IFS=: read -r file line text; do
  case "$file" in server/*/internal/*) continue ;; esac
  if [[ "$text" =~ \<(pcl|opencv2|ompl|draco|ceres|boost/beast)/ ]]; then
    breach "$file:$line: a public header includes ${BASH_REMATCH[1]} (keep it in a .cpp or internal/)"
  fi
  case "$file" in server/protocol/* | server/streaming/* | server/service/* | server/relay/*) continue ;; esac
  if [[ "$text" == *'"flatland/v1/'* ]]; then
    breach "$file:$line: protobuf types in a public header outside the wire modules"
  fi
done < <(grep -rnE '^#include' server --include='*.h')

# The client library speaks only the protocol.
while IFS=: read -r file line text; do
  dep=$(sed -E 's/.*#include "([^"/]+)\/.*/\1/' <<<"$text")
  case "$dep" in core | protocol | flatland | client) ;; *)
    breach "$file:$line: the client library must not include $dep/" ;;
  esac
done < <(grep -rnE '^#include "[a-z_]+/' client-lib)

[ $bad -eq 0 ] && echo "layout: the dependency rules hold"
exit $bad
