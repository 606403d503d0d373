#!/usr/bin/env bash
# The size of the code: lines per file of src/ and apps/ (the largest first)
# and every function longer than LIMIT lines (default 80), as the house rules
# of docs/architecture.md ask ("no function over ~80 lines without a reason
# written beside it"). Needs universal-ctags (Debian: universal-ctags).
#
#   scripts/sizes.sh [ROOT] [LIMIT]    (ROOT: a checkout, default: this one)
set -euo pipefail
root=${1:-"$(cd "$(dirname "$0")/.." && pwd)"}
limit=${2:-80}
cd "$root"
echo "# files (lines), largest first"
find src apps -name '*.[ch]pp' -print0 | xargs -0 wc -l | sort -rn | sed 1d | head -15
echo
echo "# functions over $limit lines"
ctags -R --c++-kinds=f --fields=+ne --extras=+F -o - src apps 2>/dev/null |
  awk -F'\t' -v lim="$limit" '{
    line = ""; end = ""
    for (i = 4; i <= NF; i++) { if ($i ~ /^line:/) line = substr($i, 6); if ($i ~ /^end:/) end = substr($i, 5) }
    if (line != "" && end != "" && end - line + 1 > lim && $1 !~ /^__anon/) print end - line + 1, $1, $2
  }' | sort -rn
