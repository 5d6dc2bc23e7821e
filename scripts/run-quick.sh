#!/usr/bin/env bash
# Installs the dependencies (idempotent), builds, and runs the default scene configs/quick.toml
# into out/quick (out/quick-2, ... when it exists). The README's first command.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake --preset release > /dev/null
cmake --build --preset release --target shearcell
# A fresh directory each time: shearcell never overwrites an earlier run.
out=out/quick; k=1
while [[ -e "$out" ]]; do k=$((k + 1)); out=out/quick-$k; done
echo "run-quick: writing $out" >&2
./build/release/shearcell run configs/quick.toml --out "$out" "$@"
