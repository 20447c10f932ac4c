#!/usr/bin/env bash
# Checks that every C++ source of the repository is formatted as .clang-format says (Debian 12's
# clang-format 14); with --fix, formats them in place. Exit 0 formatted, 1 not (the files named).
set -euo pipefail
cd "$(dirname "$0")/.."
fix=0
[ "${1-}" = "--fix" ] && fix=1
command -v clang-format >/dev/null || { echo "check-format: clang-format is not installed (deploy/install-deps.sh installs it)" >&2; exit 1; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.inc')
else
  mapfile -t files < <(find bench services tests idl -name '*.cpp' -o -name '*.hpp' -o -name '*.h' -o -name '*.inc')
fi
if [ "$fix" -eq 1 ]; then
  clang-format -i --style=file "${files[@]}"
  exit 0
fi
# One clang-format for every file; --dry-run -Werror names each place that is not formatted.
if ! out=$(clang-format --style=file --dry-run -Werror "${files[@]}" 2>&1); then
  printf 'check-format: not formatted (run deploy/check-format.sh --fix):\n' >&2
  printf '%s\n' "$out" | grep -o '^[^:]*\.[a-z]*' | sort -u | sed 's/^/  /' >&2
  exit 1
fi
echo "check-format: ${#files[@]} files formatted"
