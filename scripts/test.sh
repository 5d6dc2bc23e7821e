#!/usr/bin/env bash
# Installs the dependencies (idempotent), builds the release preset and runs the default test
# suite. The README's second command.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh --with-workflow
cmake --preset release > /dev/null
cmake --build --preset release
ctest --preset release
