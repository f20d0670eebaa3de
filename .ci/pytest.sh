#!/usr/bin/env bash
# The test run: every test, with real Redis, Celery, SQLite, PostgreSQL and Chromium.
set -uo pipefail
cd "$(dirname "$0")/.."
export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-$PWD/var/numba_cache}"
export RINGWHIRL_TEST_POSTGRES_URL="${RINGWHIRL_TEST_POSTGRES_URL:-postgresql+psycopg://postgres@127.0.0.1:5432/test}"
start=$(date +%s)
.venv/bin/python -m pytest -p no:cacheprovider "$@"
rc=$?
echo "test suite wall time: $(( $(date +%s) - start )) s"
if [ $rc -eq 5 ]; then echo "pytest collected no tests: failing"; exit 1; fi
exit $rc
