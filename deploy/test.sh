#!/usr/bin/env bash
# The project's test command (README, CI): build the `ci` preset (warnings as errors, asserts on), then run
# every CTest test with a per-test timeout.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash deploy/setup.sh --preset ci
ctest --preset ci -j2 --output-on-failure --timeout 900
