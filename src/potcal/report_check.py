"""The report in a headless browser: does it read and print as it should?

    python -m potcal.report_check results/dem/report.html [--chromium /usr/bin/chromium]

Opens the HTML in headless Chromium (Selenium with Debian's chromium and chromium-driver:
``apt-get install -y chromium chromium-driver``; ``pip install -c requirements.lock -e '.[test]'`` has
Selenium), once on an A4-wide screen and once with the print stylesheet (Chrome's print-media
emulation), and reports as JSON: figures that did not load or have no alt text, links to sections that
do not exist, tables that run past the page in print, and the browser's console errors.  Exits 1 if
any is found.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

A4_WIDTH_PX, A4_HEIGHT_PX = 794, 1123     # 210 x 297 mm at 96 px per inch

_MEASURE = """
const page = document.documentElement.clientWidth;
const imgs = [...document.querySelectorAll('img')];
const links = [...document.querySelectorAll('a[href^="#"]')].map(a => a.getAttribute('href').slice(1));
return {
  page_width: page,
  figures: imgs.length,
  figures_not_loaded: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).length,
  figures_without_alt: imgs.filter(i => !(i.getAttribute('alt') || '').trim()).length,
  broken_links: links.filter(id => !document.getElementById(id)),
  tables: document.querySelectorAll('table').length,
  tables_past_the_page: [...document.querySelectorAll('table')]
      .map((t, k) => [k, Math.round(t.getBoundingClientRect().right)])
      .filter(([k, right]) => right > page + 1),
};
"""


def check(html: Path, chromium: str | None = None) -> dict:
    """What a reader's browser finds in the report (see the module's doc); ``problems`` lists the failures."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    html = Path(html).resolve()
    if not html.is_file():
        raise FileNotFoundError(f"{html}: no such report")
    opts = webdriver.ChromeOptions()
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 f"--window-size={A4_WIDTH_PX},{A4_HEIGHT_PX}"):
        opts.add_argument(flag)
    profile = tempfile.mkdtemp(prefix="report-check-")
    opts.add_argument(f"--user-data-dir={profile}")
    opts.binary_location = chromium or shutil.which("chromium") or "/usr/bin/chromium"
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=opts, service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"))
    try:
        driver.get(html.as_uri())
        screen = driver.execute_script(_MEASURE)
        driver.execute_cdp_cmd("Emulation.setEmulatedMedia", {"media": "print"})
        printed = driver.execute_script(_MEASURE)
        errors = [e["message"] for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
    problems = []
    if screen["figures_not_loaded"]:
        problems.append(f"{screen['figures_not_loaded']} figure(s) did not load")
    if screen["figures_without_alt"]:
        problems.append(f"{screen['figures_without_alt']} figure(s) without alt text")
    if screen["broken_links"]:
        problems.append(f"links to missing sections: {screen['broken_links']}")
    if printed["tables_past_the_page"]:
        problems.append(f"{len(printed['tables_past_the_page'])} table(s) run past the printed page "
                        f"(index, right edge px; page {printed['page_width']} px): {printed['tables_past_the_page']}")
    if errors:
        problems.append(f"console errors: {errors}")
    return {"report": str(html), "screen": screen, "print": printed, "console_errors": errors, "problems": problems}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m potcal.report_check", description=__doc__.split("\n\n")[0])
    ap.add_argument("report", help="the report's HTML file (results/<responses>/report.html)")
    ap.add_argument("--chromium", default=None, help="Chromium binary (default: chromium on PATH)")
    args = ap.parse_args(argv)
    if not Path(args.report).is_file():
        print(f"error: report: {args.report}: no such file (the report's HTML, results/<responses>/report.html)",
              file=sys.stderr)
        return 2
    res = check(Path(args.report), args.chromium)
    print(json.dumps(res, indent=1))
    return 1 if res["problems"] else 0


if __name__ == "__main__":
    sys.exit(main())
