#!/usr/bin/env bash
# Lists every function outside tests/ longer than LIMIT lines (default 80, the style rule of
# issue 11), from universal-ctags' start and end lines (lambdas count as functions of their own).
# Exit 1 when there is one. Usage: scripts/function-length.sh [LIMIT]
set -euo pipefail
cd "$(dirname "$0")/.."
limit="${1:-80}"
if ! ctags --version 2>/dev/null | grep -q "Universal Ctags"; then
  echo "function-length: universal-ctags is needed (scripts/install-deps.sh --test installs it)" >&2
  exit 2
fi
long=$(ctags -R --languages=C++ --kinds-C++=f --fields=+ne -x \
         --_xformat='%{end} %n %F %{scope}::%N' app ui hardware core |
       awk -v limit="$limit" '$1 ~ /^[0-9]+$/ { n = $1 - $2 + 1; if (n > limit) print n, $3 ":" $2, $4 }' |
       sort -rn)
count=$(ctags -R --languages=C++ --kinds-C++=f --fields=+ne -x --_xformat='%n' app ui hardware core | wc -l)
if [[ -n "$long" ]]; then
  echo "function-length: $(wc -l <<<"$long") of $count functions are longer than $limit lines:"
  echo "$long"
  exit 1
fi
echo "function-length: all $count functions in app/ ui/ hardware/ core/ are at most $limit lines"
