#!/usr/bin/env bash
# scripts/check_layers.sh must fail on a forbidden include: a copy of the
# tree with core/vec.hpp including a study header, and one with a room the
# table does not know.
set -euo pipefail
src=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/src" "$tmp/scripts"
cp -r "$src/src/wetsilo" "$tmp/src/"
cp -r "$src/apps" "$tmp/"
cp "$src/scripts/check_layers.sh" "$tmp/scripts/"
"$tmp/scripts/check_layers.sh" "$tmp" > /dev/null  # the copy passes as the tree does
line=$(($(wc -l < "$tmp/src/wetsilo/core/vec.hpp") + 1))
echo '#include "wetsilo/study/trial.hpp"' >> "$tmp/src/wetsilo/core/vec.hpp"
if out=$("$tmp/scripts/check_layers.sh" "$tmp"); then
  echo "planted_include: check_layers.sh passed a core/ header that includes study/"; exit 1
fi
want="check_layers: src/wetsilo/core/vec.hpp:$line: core/ may not include study/ (allowed: none)"
[[ $out == *"$want"* ]] || { echo "planted_include: expected '$want', got: $out"; exit 1; }
sed -i '$ d' "$tmp/src/wetsilo/core/vec.hpp"
mkdir "$tmp/src/wetsilo/extras"
if out=$("$tmp/scripts/check_layers.sh" "$tmp"); then
  echo "planted_include: check_layers.sh passed an unknown room"; exit 1
fi
[[ $out == *"src/wetsilo/extras/ is a room the table"* ]] || { echo "planted_include: got: $out"; exit 1; }
echo "planted_include: check_layers.sh refuses both"
