"""The HTML reports in a real browser: Debian's headless Chromium (driven by Selenium through
Debian's chromedriver; .ci/run installs both) opens every page of a fresh `usde reproduce` from
disk, with no server, and the test checks that no page logs an error, that every chart has drawn
(its canvas is not blank), that zoom follows across the panels, that a controller's toggle hides
its lines in every chart, and that a table sorts; that a URDF arm's 3-D view draws, follows the
slider and the charts' cursor, and puts every link where Pinocchio's forward kinematics does (the
UR5 of example-robot-data, from its COLLADA meshes); screenshots go to target/report-screenshots.
"""

import importlib.metadata
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pinocchio as pin
import pytest
from selenium.webdriver.common.action_chains import ActionChains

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
    # WebGL for the 3-D view without a GPU: SwiftShader, Chromium's software renderer.
    for arg in ["--headless=new", "--no-sandbox", "--window-size=1300,1800",
                "--allow-file-access-from-files", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]:
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    # A page inflates its data and builds its charts and 3-D view before the tests look; on a
    # loaded two-core machine that can take seconds.
    driver.set_script_timeout(180)
    yield driver
    driver.quit()


def open_page(browser, page):
    """Opens `page` from disk and waits for its charts (their data is inflated first)."""
    browser.get(page.as_uri())
    assert browser.execute_async_script("""
        const done = arguments[arguments.length - 1];
        window.usdeReady.then(done, e => done(String(e)));""") is True, page


def view_ready(browser):
    """Waits for the page's 3-D view (if it has one) to build; whether it has."""
    return browser.execute_async_script("""
        const done = arguments[arguments.length - 1];
        if (!window.usdeViewReady) done(null); else window.usdeViewReady.then(done);""")


def view_pixels(browser):
    """How many pixels of the 3-D view differ from its background."""
    return browser.execute_script("""
        const c = window.usdeView.renderer.domElement, g = document.createElement("canvas");
        g.width = c.width; g.height = c.height;
        const x = g.getContext("2d");
        x.drawImage(c, 0, 0);
        const d = x.getImageData(0, 0, g.width, g.height).data;
        let k = 0;
        for (let i = 0; i < d.length; i += 4)
          if (Math.abs(d[i] - 0xf4) + Math.abs(d[i + 1] - 0xf5) + Math.abs(d[i + 2] - 0xf7) > 24) k++;
        return k;""")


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
    views = 0
    for page in [reproduced / "index.html", *pages]:
        open_page(browser, page)
        ready = view_ready(browser)
        errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
        assert not errors, (page, errors)
        panels = browser.execute_script(
            "return window.usdeFigures.reduce((n, f) => n + f.panels.length, 0)")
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
        if page.parent != reproduced:
            # The scenario as given (its TOML), then its parameters as run.
            source = browser.find_element(By.CSS_SELECTOR, "pre.source").text
            assert f'name = "{page.parent.name}"' in source and '"filter_constant_s"' in source, page
            # A URDF arm has its 3-D view; the SCARA (the paper's own model) has none.
            urdf = "model = \"urdf\"" in source
            assert (ready is True) == urdf, (page, ready)
            if urdf:
                views += 1
                assert view_pixels(browser) > 5000, page
                # The arm moves over the run: its last link is elsewhere at the end.
                moved = browser.execute_script("""
                    const v = window.usdeView, tip = v.tip;
                    v.show(0); const a = v.linkPosition(tip); v.show(v.frames - 1); const b = v.linkPosition(tip);
                    return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);""")
                assert moved > 0.05, (page, moved)
        browser.save_screenshot(str(SHOTS / f"{page.parent.name if page.parent != reproduced else 'index'}.png"))
    assert views >= 4, views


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
        "estimate-urdf": ["estimate", "--arm", str(ROOT / "models" / "vertical-2r.urdf"), "--log", str(arm_log),
                          "--estimator", "usde"],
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
        open_page(browser, page)
        ready = view_ready(browser)
        errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
        assert not errors, (name, errors)
        # A log of a URDF arm is shown moving in 3-D; the SCARA's (no URDF) is not.
        assert (ready is True) == (name in ("identify", "estimate-urdf")), (name, ready)
        if ready:
            assert view_pixels(browser) > 5000, name
            moved = browser.execute_script("""
                const v = window.usdeView; v.show(0); const a = v.linkPosition(v.tip);
                v.show(Math.floor(v.frames / 2)); const b = v.linkPosition(v.tip);
                return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);""")
            assert moved > 0.05, (name, moved)
            # No reference for a log: no ghost, and its box is hidden.
            assert not browser.find_element(By.ID, "view-ghost").is_displayed(), name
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
    open_page(browser, reproduced / "paper-sim" / "index.html")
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
    open_page(browser, reproduced / "index.html")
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


def test_the_view_follows_the_slider_and_the_cursor_of_a_chart(reproduced, browser):
    open_page(browser, reproduced / "gravity-panda" / "index.html")
    assert view_ready(browser) is True
    slider = browser.find_element(By.ID, "view-time")
    browser.execute_script("arguments[0].value = 150; arguments[0].dispatchEvent(new Event('input'));", slider)
    assert browser.execute_script("return window.usdeView.frame()") == 150
    clock = browser.find_element(By.ID, "view-clock").text
    assert clock == "t = %.3f s" % browser.execute_script("return window.usdeView.time(150)"), clock
    # The cursor over a chart of time (the first: the disturbance) sets the view to its time.
    over = browser.find_elements(By.CSS_SELECTOR, ".u-over")[0]
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'})", over)
    ActionChains(browser).move_to_element_with_offset(over, -over.size["width"] // 2 + 5, 0).perform()
    early = browser.execute_script("return window.usdeView.time(window.usdeView.frame())")
    ActionChains(browser).move_to_element_with_offset(over, over.size["width"] // 2 - 5, 0).perform()
    late = browser.execute_script("return window.usdeView.time(window.usdeView.frame())")
    assert early < 0.5 and late > 9.5, (early, late)
    # Play runs the arm forward in time.
    browser.execute_script("window.usdeView.show(0)")
    browser.find_element(By.ID, "view-play").click()
    # (Animation frames come at the machine's pace: wait for a few, at most a minute.)
    played = browser.execute_async_script("""
        const done = arguments[arguments.length - 1], start = performance.now();
        const poll = () => {
          const k = window.usdeView.frame();
          if (k > 3 || performance.now() - start > 60000) done(k); else setTimeout(poll, 50);
        };
        poll();""")
    browser.find_element(By.ID, "view-play").click()
    assert played > 3, played
    assert browser.find_element(By.ID, "view-play").text == "Play"
    el = browser.find_element(By.ID, "view")
    browser.execute_script("arguments[0].scrollIntoView()", el)
    el.screenshot(str(SHOTS / "view-gravity-panda.png"))


ROBOTS = pathlib.Path(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots"))


def test_a_urdf_with_meshes_is_drawn_where_pinocchio_puts_its_links(browser, tmp_path):
    urdf = ROBOTS / "ur_description" / "urdf" / "ur5_robot.urdf"
    scenario = tmp_path / "ur5.toml"
    scenario.write_text(f"""name = "ur5"
description = "UR5 (example-robot-data), its COLLADA meshes"
duration = 2.0
controllers = ["pd", "usde"]
[plant]
model = "urdf"
urdf = "{urdf}"
[reference]
kind = "sine"
amplitude = [0.5, 0.8, 0.8, 0.8, 0.8, 0.8]
omega = 2.0
[gains]
k = 0.02
eta = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
K = [5.0, 5.0, 5.0, 2.0, 1.0, 1.0]
sigma = 50.0
[execution]
mode = "sampled"
period = 1e-3
substeps = 4
""")
    out = tmp_path / "out"
    run = subprocess.run([BIN, "run", str(scenario), "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    browser.get_log("browser")  # (what earlier tests' pages logged)
    open_page(browser, out / "ur5" / "index.html")
    assert view_ready(browser) is True
    errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
    assert not errors, errors
    # Every visual mesh of the file is embedded and drawn (no warning on the page).
    assert browser.find_element(By.ID, "view-warnings").text == ""
    triangles = browser.execute_script("return window.usdeView.renderer.info.render.triangles")
    assert triangles > 10000, triangles
    assert view_pixels(browser) > 20000
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    names = [model.names[i] for i in range(1, model.njoints)]
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    assert len(links) >= 8, links
    frames = browser.execute_script("return window.usdeView.frames")
    worst = 0.0
    for run_index in (0, 1):
        browser.execute_script(f"document.getElementById('view-run').value = {run_index};"
                               "document.getElementById('view-run').dispatchEvent(new Event('change'));")
        for k in np.linspace(0, frames - 1, 7).astype(int):
            browser.execute_script(f"window.usdeView.show({k})")
            q_page = browser.execute_script(f"return window.usdeView.q({k}, {run_index})")
            # The page's joints are the arm's, root to tip; Pinocchio's by joint id.
            arm = browser.execute_script("return window.usdeView.armJoints")
            q = np.array([q_page[arm.index(n)] for n in names])
            pin.framesForwardKinematics(model, data, q)
            for link in links:
                placement = data.oMf[model.getFrameId(link, pin.FrameType.BODY)]
                where = np.array(browser.execute_script(f"return window.usdeView.linkPosition({link!r})"))
                x, y, z, w = browser.execute_script(f"return window.usdeView.linkQuaternion({link!r})")
                rotation = pin.Quaternion(w, x, y, z).toRotationMatrix()
                worst = max(worst, np.abs(where - placement.translation).max(),
                            np.abs(rotation - placement.rotation).max())
    # three.js composes in float32-rounded matrices: 1e-5 m and 1e-5 on the rotations. A wrong
    # rpy convention, axis sign or joint order is off by centimetres.
    assert np.isfinite(worst) and worst < 1e-5, worst
    el = browser.find_element(By.ID, "view")
    browser.execute_script("arguments[0].scrollIntoView()", el)
    el.screenshot(str(SHOTS / "view-ur5.png"))
