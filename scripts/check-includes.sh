#!/usr/bin/env bash
# The layering of DESIGN.md: no folder includes one that stands above it, and peers (engine and
# results; fits and control) do not include each other. Prints every offending include and exits
# 1 if any.
set -euo pipefail
cd "$(dirname "$0")/.."
rank() {
  case "$1" in
    common) echo 0 ;; solvers) echo 1 ;; engine | results) echo 2 ;; fits | control) echo 3 ;;
    studies) echo 4 ;; cli | python) echo 5 ;; *) echo -1 ;;
  esac
}
bad=0
for dir in common solvers engine results fits control studies cli python; do
  [ -d "$dir" ] || continue
  own=$(rank "$dir")
  while IFS=: read -r file line text; do
    target=$(sed -E 's/.*#include "([a-z_]+)\/.*/\1/' <<<"$text")
    [ "$target" = "$dir" ] && continue
    r=$(rank "$target")
    [ "$r" -lt 0 ] && continue
    if [ "$r" -ge "$own" ]; then
      echo "$file:$line: $dir may not include $target ($text)"
      bad=1
    fi
  done < <(grep -rnE '^#include "[a-z_]+/' "$dir" --include='*.hpp' --include='*.cpp' || true)
done
[ "$bad" -eq 0 ] && echo "include direction ok: cli, python > studies > fits, control > engine, results > solvers > common"
exit "$bad"
