#!/usr/bin/env bash
# Fails (exit 1, naming each file) when a tracked C++ source differs from the one enforced format,
# .clang-format at the repository root (STYLE.md). Fix with: clang-format -i FILE...
# Usage: deploy/check_format.sh [SOURCE_ROOT]   (default: the repository this script lives in)
set -euo pipefail

root="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
cd "${root}"
command -v clang-format >/dev/null 2>&1 || { echo "check_format.sh: clang-format is not installed" >&2; exit 1; }

# Tracked files when this is a git checkout (a CI clone is), else every source under the tree.
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.cc' '*.hpp')
else
  mapfile -t files < <(find . -path ./build -prune -o -type f \( -name '*.cpp' -o -name '*.h' \) -print)
fi
bad=()
for f in "${files[@]}"; do
  [[ -f "${f}" ]] || continue
  if ! clang-format --style=file --dry-run --Werror "${f}" >/dev/null 2>&1; then bad+=("${f}"); fi
done
if ((${#bad[@]})); then
  echo "check_format.sh: ${#bad[@]} file(s) differ from .clang-format (clang-format -i them):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "check_format.sh: ${#files[@]} files match .clang-format"
