#!/usr/bin/env bash
# The viewer's browser test: makes a small run with failures, serves it, drives Chromium.
# Usage: run.sh UNSCENE_BINARY WORK_DIR
# With UNSCENE_SCREENSHOTS=DIR it also writes docs/viewer.md's screenshots to DIR
# (viewer_planner.png, viewer_compare.png, viewer_live.png).
set -euo pipefail
unscene=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
work=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work"
"$unscene" houses --split val --count 2 --seed 5 --out "$work/houses" > /dev/null 2>&1
"$unscene" episodes --houses "$work/houses" --split val --count 6 --seed 2 --out "$work/val.json.gz" > /dev/null
"$unscene" run --houses "$work/houses" --episodes "$work/val.json.gz" --agent random --out "$work/run" --threads 2 > /dev/null 2>&1
# A second run of the same episodes (the compare page overlays it), and a run of other
# episodes under the same ids (the compare page refuses it).
"$unscene" run --houses "$work/houses" --episodes "$work/val.json.gz" --agent shortest-path --out "$work/oracle/run" --threads 2 > /dev/null 2>&1
"$unscene" episodes --houses "$work/houses" --split val --count 6 --seed 9 --out "$work/other.json.gz" > /dev/null
"$unscene" run --houses "$work/houses" --episodes "$work/other.json.gz" --agent random --out "$work/other/run" --threads 2 > /dev/null 2>&1
# A run of the depth planner (gtpoint+pointnav) on two of the same episodes: the planner's panels.
"$unscene" run --houses "$work/houses" --episodes "$work/val.json.gz" --agent gtpoint+pointnav --max-episodes 2 --out "$work/planner/run" --threads 2 > /dev/null 2>&1
# A copy of the random run, which the test turns into a run with an episode being recorded.
mkdir -p "$work/recorded" && cp -r "$work/run" "$work/recorded/run"
# Live episodes too: the paper's model (its mapper, point and navigator can be swapped) first.
"$unscene" view "$work/run" "$work/oracle/run" "$work/other/run" "$work/planner/run" "$work/recorded/run" --port 0 \
  --live --houses "$work/houses" --episodes "$work/val.json.gz" \
  --agent mapgen+pointpred+pointnav --agent gtpoint+pointnav --agent random \
  --out "$work/live" > "$work/view.log" 2>&1 &
server=$!
trap 'kill $server 2> /dev/null || true' EXIT
for _ in $(seq 50); do
  url=$(grep -o 'http://[^ ]*' "$work/view.log" || true)
  [ -n "$url" ] && break
  sleep 0.1
done
[ -n "$url" ] || { echo "viewer e2e: the server did not start"; cat "$work/view.log"; exit 1; }
if [ -n "${UNSCENE_SCREENSHOTS:-}" ]; then
  mkdir -p "$UNSCENE_SCREENSHOTS"
  UNSCENE_SCREENSHOTS=$(cd "$UNSCENE_SCREENSHOTS" && pwd)
  export UNSCENE_SCREENSHOTS
fi
cd "$here"
[ -d node_modules/playwright-core ] || npm ci --no-audit --no-fund > /dev/null
node viewer.test.mjs "$url" "$work" "$unscene"
