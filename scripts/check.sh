#!/usr/bin/env bash
# Lint, format check and type check, then the test suite (what CI runs after installing).
# --lint-only skips the tests (CI runs them first, as the README's command).
set -euo pipefail
cd "$(dirname "$0")/.."
ruff check src tests benchmarks
ruff format --check src tests benchmarks
mypy
if [ "${1:-}" != "--lint-only" ]; then
    python -m pytest tests -q
fi
