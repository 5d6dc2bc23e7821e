#!/usr/bin/env bash
# Fails when clang-tidy (.clang-tidy: bugprone-*, performance-*, functions of at most 120 lines)
# finds anything in src/ or kernels/. CI runs it after the build, which exports the compile
# commands (build/release/compile_commands.json).
set -euo pipefail
cd "$(dirname "$0")/.."
runner="$(command -v run-clang-tidy-14 || command -v run-clang-tidy)"
tidy="$(command -v clang-tidy-14 || command -v clang-tidy)"
[[ -f build/release/compile_commands.json ]] || cmake --preset release > /dev/null
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
status=0
"$runner" -clang-tidy-binary "$tidy" -p build/release -j "$(nproc)" -quiet "^$(pwd)/(src|kernels)/" \
  > "$log" 2>&1 || status=$?
if ((status != 0)) || grep -qE "(warning|error): " "$log"; then
  grep -E -A3 "(warning|error): " "$log" >&2 || tail -n 40 "$log" >&2
  echo "check-tidy: clang-tidy found problems (above)" >&2
  exit 1
fi
echo "check-tidy: src/ and kernels/ pass .clang-tidy" >&2
