#!/usr/bin/env bash
# Regenerate the scale report (issue 13 §5, issue 21): a fresh run of the scale campaign and its report
# (reports/scale/). SIZES picks the target numbers of spins (default: the shipped scale campaign's
# 100,1000,3000,10000); BOUNDS the largest n whose certified lower bound is computed (default 1000:
# the SDP bound of the 3000-spin attachments3d, nonmanifold3d and random2d instances takes tens of
# minutes, docs/campaigns.md). The campaign file that was run is kept as reports/scale/campaign.toml.
# Runs the qubo_bench found by `python` (set PYTHONPATH to a checkout to use that one).
# Usage (from anywhere): [SIZES=100,1000] [BOUNDS=1000] bash reports/regenerate_scale.sh
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${SIZES:-100,1000,3000,10000}
bounds=${BOUNDS:-1000}
db=reports/scale/results.sqlite
mkdir -p reports/scale
rm -f "$db" "$db-wal" "$db-shm"           # a fresh campaign, not a resumed one
rm -rf reports/scale/tables reports/scale/figures reports/scale/gallery
python benchmarks/make_scale_campaign.py --sizes "$sizes" > reports/scale/campaign.toml
start=$(date +%s)
python -m qubo_bench run reports/scale/campaign.toml --db "$db" --quiet --bounds "$bounds"
echo "campaign wall time: $(( $(date +%s) - start )) s (load: $(cut -d' ' -f1-3 /proc/loadavg))" >&2
python -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute('PRAGMA wal_checkpoint(TRUNCATE)'); c.close()" "$db"
python -m qubo_bench report --db "$db" -o reports/scale
