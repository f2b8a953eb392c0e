#!/usr/bin/env bash
# Regenerate the docs copy of the reproduction report from a full run:
#   docs/reproduction/report.md, summary.json, figures/*.png and figures/anim_C1.gif,
#   report_first_viewport.png (report.html's first 1280 x 900 viewport in headless chromium),
# and the README's summary of the verdicts (between its "verdicts" markers) from that summary.
# Usage: scripts/update_docs_report.sh          (uses `python` on PATH; PYTHON=... to choose)
# The run goes to a temporary folder that is removed afterwards; only those files are copied
# (the run's PDFs, tables, tuning and study folders stay out of the repository). Figures in
# docs/reproduction/figures that the run did not write are listed, never deleted.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
python="${PYTHON:-python}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$python" -m spacerobot.cli reproduce --out "$tmp/run"
dest="$root/docs/reproduction"
mkdir -p "$dest/figures"
cp "$tmp/run/report.md" "$tmp/run/summary.json" "$dest/"
cp "$tmp/run/figures/"*.png "$tmp/run/figures/anim_C1.gif" "$dest/figures/"
chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1280,900 \
    --screenshot="$dest/report_first_viewport.png" "file://$tmp/run/report.html" 2>/dev/null
for f in "$dest/figures/"*; do
    [ -e "$tmp/run/figures/$(basename "$f")" ] || echo "stale (not written by this run): $f"
done
"$python" - "$root/README.md" "$dest/summary.json" <<'PY'
import json
import sys

from spacerobot.reproduce.report import README_BEGIN, README_END, readme_block

readme, summary = sys.argv[1], sys.argv[2]
with open(readme, encoding="utf-8") as fh:
    text = fh.read()
start, end = text.index(README_BEGIN), text.index(README_END) + len(README_END)
with open(summary, encoding="utf-8") as fh:
    block = readme_block(json.load(fh))
with open(readme, "w", encoding="utf-8") as fh:
    fh.write(text[:start] + block + text[end:])
PY
echo "updated $dest and the README's summary of the verdicts from a full run"
