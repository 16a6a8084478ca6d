#!/usr/bin/env bash
# Regenerate the scale report (issue 13 §5): a fresh run of the scale campaign and its report
# (reports/scale/). SIZES picks the target numbers of spins (default: the shipped scale campaign's
# 100,1000,3000,10000); the committed report is the default sizes, run in resumed pieces (docs/campaigns.md).
# The campaign file that was run is kept as reports/scale/campaign.toml.
# Usage (from anywhere): [SIZES=100,1000] bash reports/regenerate_scale.sh
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${SIZES:-100,1000,3000,10000}
db=reports/scale/results.sqlite
mkdir -p reports/scale
rm -f "$db" "$db-wal" "$db-shm"           # a fresh campaign, not a resumed one
rm -rf reports/scale/tables reports/scale/figures reports/scale/gallery
python benchmarks/make_scale_campaign.py --sizes "$sizes" > reports/scale/campaign.toml
qubo-bench run reports/scale/campaign.toml --db "$db" --quiet --bounds
python -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute('PRAGMA wal_checkpoint(TRUNCATE)'); c.close()" "$db"
qubo-bench report --db "$db" -o reports/scale
