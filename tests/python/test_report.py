"""The HTML reports in a real browser: Debian's headless Chromium (driven by Selenium through
Debian's chromedriver; .ci/run installs both) opens every page of a fresh `usde reproduce` from
disk, with no server, and the test checks that no page logs an error, that every chart has drawn
(its canvas is not blank), that zoom follows across the panels, that a controller's toggle hides
its lines in every chart, and that a table sorts; screenshots go to target/report-screenshots.
"""

import os
import pathlib
import shutil
import subprocess

import pytest

from oracle import BIN

ROOT = pathlib.Path(__file__).resolve().parents[2]
CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")
if not (CHROMIUM and DRIVER):
    if os.environ.get("CI"):
        raise RuntimeError("chromium and chromedriver are missing: .ci/run installs them (apt-get)")
    pytest.skip("no chromium/chromedriver (apt-get install chromium chromium-driver)", allow_module_level=True)

from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402

SHOTS = ROOT / "target" / "report-screenshots"


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "out"
    run = subprocess.run([BIN, "reproduce", "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return out


@pytest.fixture(scope="module")
def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1300,1800",
                "--allow-file-access-from-files"]:
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    yield driver
    driver.quit()


def drawn_pixels(browser):
    """Per chart, how many pixels of its canvas are not transparent."""
    return browser.execute_script("""
        return window.usdeCharts.map(u => {
            const c = u.ctx.canvas, d = u.ctx.getImageData(0, 0, c.width, c.height).data;
            let k = 0;
            for (let i = 3; i < d.length; i += 4) if (d[i] > 0) k++;
            return k;
        });""")


def test_every_page_opens_from_disk_draws_and_logs_no_error(reproduced, browser):
    SHOTS.mkdir(parents=True, exist_ok=True)
    pages = sorted(reproduced.glob("*/index.html"))
    assert len(pages) >= 8, pages
    for page in [reproduced / "index.html", *pages]:
        browser.get(page.as_uri())
        errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
        assert not errors, (page, errors)
        panels = browser.execute_script(
            "return JSON.parse(document.getElementById('figure-data').textContent)"
            ".reduce((n, f) => n + f.panels.length, 0)")
        charts = browser.execute_script("return window.usdeCharts.length")
        assert charts == panels, page
        if page.parent != reproduced:
            assert charts >= 10, page
            # Every chart has drawn: lines, not only axes (an empty chart has a few thousand
            # pixels of frame and text).
            pixels = drawn_pixels(browser)
            assert min(pixels) > 3000, (page, pixels)
        rows = browser.find_elements(By.CSS_SELECTOR, "table.sortable tbody tr")
        assert rows, page
        browser.save_screenshot(str(SHOTS / f"{page.parent.name if page.parent != reproduced else 'index'}.png"))


@pytest.fixture(scope="module")
def commands(reproduced, tmp_path_factory):
    """Every other command's folder, on reproduce's own logs."""
    out = tmp_path_factory.mktemp("commands")
    short = out / "short.toml"
    short.write_text((ROOT / "scenarios" / "paper-exp-sine.toml").read_text().replace("duration = 10.0", "duration = 2.0"))
    log, arm_log = reproduced / "paper-exp-sine" / "mude.csv", reproduced / "gravity-2r" / "mude.csv"
    runs = {
        "run": ["run", str(short)],
        "estimate": ["estimate", "--arm", "scara", "--log", str(log), "--estimator", "gmo"],
        "detect": ["detect", "--arm", "scara", "--log", str(log), "--threshold", "2"],
        "identify": ["identify", "--arm", str(ROOT / "models" / "vertical-2r.urdf"), "--log", str(arm_log)],
        "sweep": ["sweep", str(short), "--set", "gains.k=0.02,0.1"],
        "tune": ["tune", str(short), "--param", "gains.k", "--range", "0.01..0.2"],
    }
    for name, args in runs.items():
        run = subprocess.run([BIN, *args, "--out", str(out / name)], capture_output=True, text=True)
        assert run.returncode == 0, (name, run.stderr)
    return out, list(runs)


def test_every_command_writes_a_page_that_draws(commands, browser):
    out, names = commands
    for name in names:
        page = out / name / "index.html"
        if name == "run":
            page = out / name / "paper-exp-sine" / "index.html"
            assert (out / name / "index.html").exists()
        browser.get(page.as_uri())
        errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
        assert not errors, (name, errors)
        charts = browser.execute_script("return window.usdeCharts.length")
        assert charts >= 1, name
        assert min(drawn_pixels(browser)) > 3000, name
        # The full data is a click away: every table the command wrote is linked.
        links = {a.get_attribute("href").rsplit("/", 1)[-1] for a in browser.find_elements(By.CSS_SELECTOR, ".links a")}
        data = {p.name for p in page.parent.iterdir() if p.suffix in (".csv", ".parquet", ".json", ".urdf")}
        assert data and data <= links | {"metrics.json"}, (name, data - links)
        if name in ("detect", "identify"):
            assert browser.find_elements(By.CSS_SELECTOR, "table.sortable tbody tr"), name
        browser.save_screenshot(str(SHOTS / f"command-{name}.png"))


def test_zoom_follows_and_a_toggle_hides_a_controller_everywhere(reproduced, browser):
    browser.get((reproduced / "paper-sim" / "index.html").as_uri())
    # Zoom one chart: every other follows.
    browser.execute_script("window.usdeCharts[0].setScale('x', {min: 5, max: 6});")
    # (uPlot commits a change in a microtask: read it in the next script.)
    scales = browser.execute_script("return window.usdeCharts.map(u => [u.scales.x.min, u.scales.x.max]);")
    assert all(s == [5, 6] for s in scales), scales
    boxes = browser.find_elements(By.CSS_SELECTOR, "#toggles input")
    labels = [b.get_attribute("data-label") for b in boxes]
    # One toggle per controller, for its lines in every figure ("USDE", "USDE eps_hat").
    assert "USDE" in labels and not any(label.startswith("USDE ") for label in labels), labels
    usde = labels.index("USDE")
    before = drawn_pixels(browser)
    boxes[usde].click()
    mine = """const mine = s => s.label === "USDE" || s.label.startsWith("USDE ");"""
    shown = browser.execute_script(mine + """
        return window.usdeCharts.flatMap(u => u.series.filter(mine).map(s => s.show));""")
    assert len(shown) >= 4 and not any(shown), shown
    # Others stay on, and the charts with that line drew less.
    others = browser.execute_script(mine + """
        return window.usdeCharts.flatMap(u => u.series.slice(1).filter(s => !mine(s)).map(s => s.show));""")
    assert others and all(others)
    after = drawn_pixels(browser)
    assert sum(after) < sum(before)
    browser.save_screenshot(str(SHOTS / "paper-sim-toggled.png"))
    boxes[usde].click()
    assert all(browser.execute_script(mine + """
        return window.usdeCharts.flatMap(u => u.series.filter(mine).map(s => s.show));"""))


def test_a_table_sorts_by_a_column(reproduced, browser):
    browser.get((reproduced / "index.html").as_uri())
    header = browser.find_elements(By.CSS_SELECTOR, "table.sortable th")
    column = next(i for i, h in enumerate(header) if h.text.startswith("rmse_e"))
    header[column].click()

    def values():
        cells = browser.find_elements(By.CSS_SELECTOR, f"table.sortable tbody tr td:nth-child({column + 1})")
        return [float(c.text) for c in cells]

    v = values()
    assert len(v) > 20 and v == sorted(v)
    header[column].click()
    assert values() == sorted(v, reverse=True)


def test_the_report_adds_at_most_10_mb(reproduced):
    size = sum(p.stat().st_size for p in reproduced.rglob("index.html"))
    assert size <= 10_000_000, size
