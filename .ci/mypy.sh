#!/usr/bin/env bash
# The type checker on the library, as a ratchet: the error count may only fall. When it falls,
# lower .ci/mypy-baseline to the new count in the same commit.
set -uo pipefail
cd "$(dirname "$0")/.."
baseline=$(cat .ci/mypy-baseline)
output=$(mypy sb3_hgat 2>&1)
count=$(printf '%s\n' "$output" | grep -c ': error:' || true)
echo "mypy: $count errors in sb3_hgat (baseline $baseline)"
if [ "$count" -gt "$baseline" ]; then
  printf '%s\n' "$output" | grep ': error:'
  echo "mypy: $count errors, more than the baseline's $baseline: fix the new ones" >&2
  exit 1
fi
