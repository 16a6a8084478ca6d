#!/usr/bin/env bash
# Regenerate the committed reports: a fresh run of the default campaign and its report
# (reports/default/), and the reproduction of the seed paper (reports/reproduce/).
# Usage (from anywhere): bash reports/regenerate.sh
set -euo pipefail
cd "$(dirname "$0")/.."
db=reports/default/results.sqlite
mkdir -p reports/default
rm -f "$db" "$db-wal" "$db-shm"           # a fresh campaign, not a resumed one
rm -rf reports/default/tables reports/default/figures reports/default/gallery reports/reproduce
python -m qubo_bench run --db "$db" --quiet --bounds
python -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute('PRAGMA wal_checkpoint(TRUNCATE)'); c.close()" "$db"
python -m qubo_bench report --db "$db" -o reports/default
python -m qubo_bench reproduce -o reports/reproduce
