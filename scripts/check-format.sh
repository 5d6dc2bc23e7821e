#!/usr/bin/env bash
# Fails when a tracked C++ file differs from .clang-format (CI runs it; `--fix` reformats in place).
set -euo pipefail
cd "$(dirname "$0")/.."
formatter="$(command -v clang-format-14 || command -v clang-format)"
mapfile -t files < <(git ls-files '*.h' '*.cpp')
if [[ "${1:-}" == "--fix" ]]; then exec "$formatter" -i "${files[@]}"; fi
"$formatter" --dry-run -Werror "${files[@]}"
echo "check-format: ${#files[@]} files match .clang-format" >&2
