#!/usr/bin/env bash
# report.html in headless Chromium (ctest report_browser_test; also makes the README screenshot).
#   scripts/report_screenshot_test.sh STARCAL WORKDIR [FRAMES] [SCREENSHOT.png]
# Simulates three short OG-VT rotation series, runs `starcal run` (joint + analyses, with the truth) and
# `starcal report`, loads the page in headless Chromium and checks that the page's status says
# every figure rendered, that every plot container holds a drawn Plotly figure and that the
# browser logged no console errors. Exit 77 (skip) without /usr/bin/chromium or plotly.min.js.
set -euo pipefail
starcal=${1:?usage: $0 STARCAL WORKDIR [FRAMES] [SCREENSHOT.png]}
work=${2:?usage: $0 STARCAL WORKDIR [FRAMES] [SCREENSHOT.png]}
frames=${3:-12}
screenshot=${4:-}
chromium=${CHROMIUM:-/usr/bin/chromium}
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
plotly=${STARCAL_PLOTLY_JS:-$root/third_party/js/node_modules/plotly.js-dist-min/plotly.min.js}
if [ ! -x "$chromium" ]; then echo "SKIP: $chromium not installed (Debian package chromium)"; exit 77; fi
if [ ! -f "$plotly" ]; then echo "SKIP: $plotly absent (scripts/install-js-deps.sh)"; exit 77; fi
export STARCAL_PLOTLY_JS="$plotly"
rm -rf "$work"
mkdir -p "$work"
# Three series at different lens temperatures and the lens's design grid, so that every analysis
# (temperature, spectral classes, design distortion, repeatability) and so every figure exists.
"$starcal" simulate --preset ogvt --mode rotation --series 3 --frames "$frames" --temperature-start-c 18 \
  --temperature-end-c 19 --out "$work/series" > "$work/simulate.log"
"$starcal" run "$work/series/manifest.json" --out "$work/out" --design-grid "$work/series/design_distortion.csv" \
  --truth "$work/series/truth.json" --quiet > "$work/run.log"
grep -q "; 0 notes)" "$work/run.log" || { echo "FAIL: the report has notes (figures missing)"; cat "$work/run.log"; exit 1; }
grep -q "^report: " "$work/run.log" || { echo "FAIL: starcal run wrote no report"; cat "$work/run.log"; exit 1; }
rm "$work/out/report.html"
"$starcal" report "$work/out" > "$work/report.log"
page="$work/out/report.html"
test -s "$page" || { echo "FAIL: no $page"; exit 1; }

chrome_flags=(--headless --no-sandbox --disable-gpu --disable-background-networking --no-first-run
              --no-default-browser-check --disable-extensions --hide-scrollbars
              --user-data-dir="$work/chromium-profile" --virtual-time-budget=20000
              --enable-logging=stderr --v=0)
timeout 60 "$chromium" "${chrome_flags[@]}" --dump-dom "file://$(realpath "$page")" \
  > "$work/dom.html" 2> "$work/chromium.log" || { echo "FAIL: chromium failed"; tail -5 "$work/chromium.log"; exit 1; }

python3 - "$work/dom.html" "$work/chromium.log" <<'PY'
import re, sys
from html.parser import HTMLParser
dom = open(sys.argv[1], encoding="utf-8").read()
log = open(sys.argv[2], encoding="utf-8", errors="replace").read()

class Plots(HTMLParser):
    """Collects every <div class="plot"> and whether a Plotly main-svg was drawn inside it."""
    def __init__(self):
        super().__init__()
        self.stack, self.plots, self.status = [], {}, None
    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        tag_void = tag in ("br", "img", "input", "meta", "link", "hr", "area", "base", "col", "wbr")
        if a.get("id") == "report-status":
            self.status = a.get("data-state")
        if tag == "div" and "plot" in (a.get("class") or "").split():
            self.plots[a["id"]] = 0
            owner = a["id"]
        else:
            owner = None
        if "main-svg" in (a.get("class") or "").split():
            for o in self.stack:
                if o is not None:
                    self.plots[o] += 1
        if not tag_void:
            self.stack.append(owner)
    def handle_startendtag(self, tag, attrs):  # <x/>: no end tag follows
        self.handle_starttag("br", attrs)
    def handle_endtag(self, tag):
        if self.stack:
            self.stack.pop()

p = Plots()
p.feed(dom)
status = re.search(r'id="report-status"[^>]*>([^<]*)<', dom)
problems = []
if p.status != "ok":
    problems.append("page status %r: %s" % (p.status, status.group(1) if status else "missing"))
if not p.plots:
    problems.append("no plot containers")
empty = [k for k, v in p.plots.items() if v == 0]
if empty:
    problems.append("empty plot containers: " + ", ".join(empty))
# Nothing clipped: every axis title lies inside its figure's SVG (a right axis once had its
# title cut off by a 20 px margin); rotated y titles extend ~8 px either side of their x.
for m in re.finditer(r'<div id="(fig-[^"]+)" class="plot[^"]*"', dom):
    seg = dom[m.end():]
    nxt = re.search(r'<div id="fig-[^"]+" class="plot', seg)
    seg = seg[:nxt.start()] if nxt else seg
    svg = re.search(r'<svg class="main-svg"[^>]*width="([\d.]+)" height="([\d.]+)"', seg)
    if not svg:
        continue
    width, height = float(svg.group(1)), float(svg.group(2))
    for t in re.finditer(r'<text class="(x\d?title|y\d?title)"[^>]*?x="([-\d.]+)" y="([-\d.]+)"', seg):
        x, y = float(t.group(2)), float(t.group(3))
        if not (8 <= x <= width - 8 and 0 <= y <= height):
            problems.append("%s: %s at (%.0f, %.0f) outside the %.0f x %.0f figure" % (m.group(1), t.group(1), x, y, width, height))
console_errors = [l for l in log.splitlines() if "CONSOLE" in l and ("rror" in l or "Uncaught" in l)]
if console_errors:
    problems.append("console errors: " + " | ".join(console_errors[:5]))
if problems:
    print("FAIL: " + "; ".join(problems))
    sys.exit(1)
print("ok: %d plot containers drawn (%s)" % (len(p.plots), status.group(1)))
PY

if [ -n "$screenshot" ]; then
  timeout 60 "$chromium" "${chrome_flags[@]}" --window-size=1280,2400 --screenshot="$screenshot" \
    "file://$(realpath "$page")" 2>> "$work/chromium.log" >/dev/null
  test -s "$screenshot" && echo "screenshot: $screenshot"
fi
