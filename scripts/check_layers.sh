#!/usr/bin/env bash
# The layering of the code (docs/architecture.md): each room of src/wetsilo/
# (and apps/) may include only the rooms listed for it below. Fails, naming
# every forbidden include with its file and line, when one includes another
# room, and when a room appears that the table does not know.
#
#   scripts/check_layers.sh [ROOT]     (ROOT: the repository, default: this one)
set -euo pipefail
root=${1:-"$(cd "$(dirname "$0")/.." && pwd)"}

# room: the rooms it may include (besides itself), lowest first.
declare -A allowed=(
  [core]=""
  [contact]="core"
  [walls]="core"
  [neighbor]="core contact walls"
  [sim]="core contact walls neighbor"
  [silo]="core contact walls neighbor sim"
  [config]="core contact walls neighbor sim silo"
  [files]="core contact walls neighbor sim silo"
  [pictures]="core contact walls neighbor sim silo config files"
  [study]="core contact walls neighbor sim silo config files pictures"
  [apps]="core contact walls neighbor sim silo config files pictures study"
)

status=0
for dir in "$root"/src/wetsilo/*/; do
  room=$(basename "$dir")
  if [[ -z ${allowed[$room]+x} ]]; then
    echo "check_layers: src/wetsilo/$room/ is a room the table in scripts/check_layers.sh does not know"
    status=1
  fi
done

check_room() {  # room, folder
  local room=$1 folder=$2 file line target
  [[ -d $folder ]] || return 0
  while IFS=: read -r file line target; do
    [[ $target == "$room" ]] && continue
    if [[ " ${allowed[$room]} " != *" $target "* ]]; then
      echo "check_layers: ${file#"$root"/}:$line: $room/ may not include $target/ (allowed: ${allowed[$room]:-none})"
      status=1
    fi
  done < <(grep -rnoE '#include "wetsilo/[a-z_]+/' "$folder" --include='*.hpp' --include='*.cpp' |
             sed -E 's|#include "wetsilo/([a-z_]+)/$|\1|')
}

for room in "${!allowed[@]}"; do
  [[ $room == apps ]] && continue
  check_room "$room" "$root/src/wetsilo/$room"
done
check_room apps "$root/apps"

if ((status == 0)); then
  echo "check_layers: every include of src/wetsilo/ and apps/ follows the layers"
fi
exit $status
