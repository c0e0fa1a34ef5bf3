#!/usr/bin/env python3
"""Render a ridesweep report in headless Chromium and check what a person would see.

Usage: browser_check.py REPORT/index.html SCREENSHOT.png [--chromium BINARY]

A copy of the page with a checker script appended is loaded with --dump-dom: after the load
event the script measures every <figure> (its inline SVG must have a size and drawn marks and
text; a figure that shades a limit must show the warning shade it names), every <img> (none
may be broken), every navigation link (it must lead to a section that draws something), the
page's visible text (no literal backtick) and the page height, and writes them into the DOM.
A figure fails with an empty plot area (no data series) or a series (a legend entry) whose
colour the SVG paints nowhere left of the legend that shows (`data-series` names each series'
colour, `data-legend-left` where the legend begins).
Console messages are read from Chromium's log. Then the original page is screenshot at its
full height. Prints a JSON summary; exits 1 when a check fails. Standard library only.
"""
import argparse
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

CHECKER = """<script>
window.addEventListener('load', () => {
  const figures = [...document.querySelectorAll('figure')].map(f => {
    const svg = f.querySelector('svg');
    if (!svg) return {id: f.id, svg: false};
    const box = svg.getBoundingClientRect();
    // Per colour: the series drawn in it, against the SVG elements stroked or filled in it
    // left of the legend (each series draws at least one there).
    const series = (f.dataset.series || '').split(' ').filter(Boolean).map(t => t.split(':'));
    // Only what shows: a line of two distinct points or more, a polygon of three, a bar
    // with an area (a one-point polyline, or a zero-width bar, draws nothing).
    const shows = e => {
      const tag = e.tagName.toLowerCase();
      const corners = () => new Set((e.getAttribute('points') || '').trim().split(/\s+/).filter(Boolean)).size;
      if (tag === 'polyline') return corners() >= 2;
      if (tag === 'polygon') return corners() >= 3;
      if (tag === 'rect') return +e.getAttribute('width') > 0 && +e.getAttribute('height') > 0;
      return true;
    };
    const legendLeft = +(f.dataset.legendLeft || 1e9);
    const painted = c => [...svg.querySelectorAll('*')].filter(e => shows(e) && e.getBBox().x < legendLeft &&
      [e.getAttribute('stroke'), e.getAttribute('fill')].some(v => v && v.toLowerCase() === c)).length;
    const starved = [...new Set(series.map(s => s[0]))].filter(c => {
      const mine = series.filter(s => s[0] === c);
      return painted(c) < mine.length;
    });
    return {id: f.id, svg: true, width: box.width, height: box.height, series: series.length, starved,
            marks: svg.querySelectorAll('polyline,path,rect,line,circle,polygon').length,
            texts: svg.querySelectorAll('text').length,
            caption: (f.querySelector('figcaption') || {}).textContent || '',
            warning: f.dataset.warning || null,
            warningShown: !!f.dataset.warning && svg.outerHTML.toLowerCase().includes(f.dataset.warning.toLowerCase())};
  });
  const nav = [...document.querySelectorAll('nav a')].map(a => {
    const target = document.querySelector(a.getAttribute('href'));
    return {href: a.getAttribute('href'), draws: !!target && target.querySelectorAll('figure,table').length > 0};
  });
  const backticks = (document.body.innerText.match(/`/g) || []).length;
  const images = [...document.images].map(i => ({src: i.src, ok: i.complete && i.naturalWidth > 0}));
  const out = document.createElement('pre');
  out.id = 'ridesweep-check';
  out.textContent = JSON.stringify({figures, images, nav, backticks, height: document.documentElement.scrollHeight,
                                    sections: document.querySelectorAll('section').length});
  document.body.appendChild(out);
});
</script>"""

BASE_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
              "--disable-extensions", "--disable-background-networking"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("index")
    ap.add_argument("screenshot")
    ap.add_argument("--chromium", default=os.environ.get("RIDESWEEP_CHROMIUM", "chromium"))
    args = ap.parse_args()
    chromium = shutil.which(args.chromium) or args.chromium
    index = os.path.abspath(args.index)
    folder = os.path.dirname(index)
    page = open(index, encoding="utf-8").read()
    failures = []
    profile = tempfile.mkdtemp(prefix="ridesweep-chromium-")
    flags = BASE_FLAGS + [f"--user-data-dir={profile}"]
    # The copy sits beside the page so that its relative links resolve the same way.
    fd, probe = tempfile.mkstemp(suffix=".html", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(page.replace("</body>", CHECKER + "</body>"))
        run = subprocess.run(
            [chromium, *flags, "--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000",
             "--dump-dom", "file://" + probe],
            capture_output=True, text=True, timeout=180)
    finally:
        os.unlink(probe)
    found = re.search(r'<pre id="ridesweep-check">(.*?)</pre>', run.stdout, re.S)
    if not found:
        print(json.dumps({"pass": False, "failures": ["the checker did not run"],
                          "stderr": run.stderr[-3000:]}, indent=1))
        return 1
    check = json.loads(html.unescape(found.group(1)))
    console = [line for line in run.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line]
    if console:
        failures.append(f"console messages: {console[:5]}")
    if not check["figures"]:
        failures.append("no figures on the page")
    for fig in check["figures"]:
        if not fig["svg"]:
            failures.append(f"{fig['id']}: no inline SVG")
        elif fig["width"] < 300 or fig["height"] < 150 or fig["marks"] < 5 or fig["texts"] < 3:
            failures.append(f"{fig['id']}: rendered {fig['width']:.0f}x{fig['height']:.0f} px with "
                            f"{fig['marks']} marks and {fig['texts']} texts")
        elif fig["series"] == 0:
            failures.append(f"{fig['id']}: an empty plot area (no data series)")
        elif fig["starved"]:
            failures.append(f"{fig['id']}: a legend entry or series without data (colours {fig['starved']})")
        if not fig.get("caption", "").strip():
            failures.append(f"{fig['id']}: no caption")
        if fig.get("warning") and not fig.get("warningShown"):
            failures.append(f"{fig['id']}: shades a limit but its SVG has no {fig['warning']} fill")
    for link in check["nav"]:
        if not link["draws"]:
            failures.append(f"navigation link {link['href']} leads to a section that draws nothing")
    if check["backticks"]:
        failures.append(f"{check['backticks']} literal backtick(s) in the page's visible text")
    for img in check["images"]:
        if not img["ok"]:
            failures.append(f"broken image {img['src']}")
    # Each figure is drawn about 500 px high: the page must be at least that tall per figure.
    if check["height"] < 400 * len(check["figures"]):
        failures.append(f"page height {check['height']} px for {len(check['figures'])} figures")
    height = min(max(check["height"], 800), 30000)
    shot = subprocess.run(
        [chromium, *flags, f"--window-size=1280,{height}", f"--screenshot={os.path.abspath(args.screenshot)}",
         "file://" + index],
        capture_output=True, text=True, timeout=180)
    if shot.returncode != 0 or not os.path.exists(args.screenshot) or os.path.getsize(args.screenshot) < 10000:
        failures.append(f"screenshot failed: {shot.stderr[-500:]}")
    shutil.rmtree(profile, ignore_errors=True)
    summary = {"pass": not failures, "failures": failures, "figures": len(check["figures"]),
               "warning_figures": sum(1 for f in check["figures"] if f.get("warning")),
               "nav_links": len(check["nav"]),
               "sections": check["sections"], "height_px": check["height"], "screenshot": args.screenshot}
    print(json.dumps(summary, indent=1))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
