#!/usr/bin/env bash
# Lint, format check, type check and the test suite: what CI runs after installing.
set -euo pipefail
cd "$(dirname "$0")/.."
ruff check src tests benchmarks
ruff format --check src tests benchmarks
mypy
python -m pytest tests -q
