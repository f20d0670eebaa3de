"""The dashboard in a real browser (Debian chromium via Playwright) against the live stack.

Submits a reduced demo through the design form, follows the live progress bar to the results and
checks that the compressor-end cascade is drawn; an invalid clearance shows the API's message next
to its field. A screenshot of the run page lands in ``var/screenshots/run_page.png``. Runs whose
progress the tests write themselves (``repo``, on the stack's database, no worker) check that the
points so far update the figures in place and what a fanned-out run shows while assembling.
"""

from __future__ import annotations

import json
import re
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from backend.db import repo
from backend.db.models import RunResultRow
from backend.db.session import session_factory
from tests.conftest import reduced_demo
from worker.housing_store import BUILDING, waiting_for

pytestmark = [pytest.mark.browser, pytest.mark.e2e]

sync_api = pytest.importorskip("playwright.sync_api")

ROOT = Path(__file__).resolve().parents[2]
SCREENSHOTS = ROOT / "var" / "screenshots"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
RUN_TIMEOUT_MS = 120_000


def _base_url(stack: object) -> str:
    url = getattr(stack, "url", None) or getattr(stack, "api_url", None)
    assert url, "live_stack has no url"
    return str(url).rstrip("/")


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} is missing: apt-get install -y chromium")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser, live_stack):  # type: ignore[no-untyped-def]
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.base = _base_url(live_stack)  # type: ignore[attr-defined]
    pg.js_errors = errors  # type: ignore[attr-defined]
    yield pg
    context.close()


def _open_home(page) -> None:  # type: ignore[no-untyped-def]
    page.goto(page.base + "/")
    page.wait_for_selector('[name="operating.speeds_rpm"]', timeout=20_000)


def test_submit_reduced_demo_and_see_cascade(page) -> None:  # type: ignore[no-untyped-def]
    expect = sync_api.expect
    _open_home(page)
    # Reduce the demo through the form: three speed points, short settle/record windows.
    page.fill("#design-name", "browser test: reduced demo")
    page.fill('[name="operating.speeds_rpm"]', "20000, 100000, 200000")
    page.fill('[name="analysis.settle_time_s"]', "0.02")
    page.fill('[name="analysis.record_time_s"]', "0.02")
    # Units come from the field-name suffixes.
    expect(page.locator('[data-field="analysis.settle_time_s"] .unit')).to_have_text("s")
    expect(page.locator('[data-field="operating.speeds_rpm"] .unit')).to_have_text("rpm")

    page.click("#submit-run")
    page.wait_for_url(re.compile(r".*#/runs/\d+$"), timeout=20_000)
    run_id = int(page.url.rsplit("/", 1)[1])

    progress = page.locator("#run-progress")
    expect(progress).to_be_visible()
    assert 0.0 <= float(progress.evaluate("el => el.value")) <= 1.0
    expect(page.locator("#progress-text")).to_contain_text("%")

    # Wait for the cascade, or for the run to end some other way (then say why).
    page.wait_for_selector("[data-figure=cascade_compressor].drawn, #run-error, .run-note",
                           timeout=RUN_TIMEOUT_MS)
    if page.locator("#run-error, .run-note").count():
        pytest.fail(f"run {run_id} did not succeed: "
                    f"{page.locator('#run-error, .run-note').first.inner_text()}")
    fig = page.locator("[data-figure=cascade_compressor].drawn")
    expect(page.locator("#run-status")).to_have_text("succeeded")
    assert float(progress.evaluate("el => el.value")) == pytest.approx(1.0)
    expect(page.locator("#progress-text")).to_contain_text("3 of 3 speed points")
    # A real plot: Plotly's SVG with a heatmap layer holding the colour map image.
    assert fig.locator(".main-svg").count() >= 1
    assert fig.locator(".heatmaplayer .hm").count() >= 1
    assert fig.locator(".heatmaplayer image").count() >= 1
    # Every figure the API lists gets its own div and gets drawn.
    names = page.evaluate(f"fetch('/api/v1/runs/{run_id}/figures').then(r => r.json())")["names"]
    assert "cascade_compressor" in names
    for name in names:
        page.locator(f'[data-figure="{name}"].drawn').wait_for(timeout=30_000)
    # Download links and the speed-point table.
    expect(page.locator("#download-summary")).to_have_attribute(
        "href", f"/api/v1/runs/{run_id}/summary")
    expect(page.locator("#speed-points tbody tr")).to_have_count(3)

    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOTS / "run_page.png"), full_page=True)

    # The URL is a deep link: reloading it shows the same run with its figures.
    page.reload()
    page.locator("[data-figure=cascade_compressor].drawn").wait_for(timeout=30_000)
    # The home page lists the run; the runs table links to it.
    page.goto(page.base + "/#/")
    link = page.locator(f'#runs-panel a[href="#/runs/{run_id}"]')
    expect(link).to_be_visible(timeout=10_000)
    assert not page.js_errors, page.js_errors


def test_invalid_clearance_shows_field_error(page) -> None:  # type: ignore[no-untyped-def]
    expect = sync_api.expect
    _open_home(page)
    page.fill('[name="bearings.0.inner_clearance_um"]', "-5")
    page.click("#submit-run")
    error = page.locator('[data-field="bearings.0.inner_clearance_um"] .field-error')
    expect(error).to_contain_text("greater than 0", timeout=15_000)
    expect(page.locator("#form-errors")).to_contain_text("bearings.0.inner_clearance_um")
    expect(page.locator("#submit-status")).to_contain_text("validation error")
    assert "#/runs/" not in page.url
    # Fixing the field clears its message.
    page.fill('[name="bearings.0.inner_clearance_um"]', "15")
    expect(error).to_have_text("")
    assert not page.js_errors, page.js_errors


def _api(base: str, method: str, path: str, body: dict | None = None) -> dict:
    req = urllib.request.Request(base + "/api/v1" + path, method=method,
                                 data=None if body is None else json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


def test_compare_page_differences_and_overlays(page) -> None:  # type: ignore[no-untyped-def]
    expect = sync_api.expect
    ids = []
    for outer in (45.0, 30.0):
        spec = reduced_demo(speeds=(50000.0, 150000.0))
        spec["name"] = f"outer clearance {outer:g} um"
        spec["description"] = f"a long free-text description, outer clearance {outer:g} um " * 8
        for b in spec["bearings"]:
            b["outer_clearance_um"] = outer
        design = _api(page.base, "POST", "/designs", {"name": spec["name"], "spec": spec})
        ids.append(_api(page.base, "POST", f"/designs/{design['id']}/runs", {})["id"])
    deadline = time.monotonic() + RUN_TIMEOUT_MS / 1000
    for rid in ids:
        while (run := _api(page.base, "GET", f"/runs/{rid}"))["status"] in ("queued", "running"):
            assert time.monotonic() < deadline, f"run {rid} did not finish"
            time.sleep(0.5)
        assert run["status"] == "succeeded", run

    page.goto(page.base + f"/#/compare?runs={ids[0]},{ids[1]}")
    row = page.locator("#differences tbody tr", has_text="bearings.0.outer_clearance_um")
    expect(row).to_be_visible(timeout=20_000)
    expect(row.locator("td")).to_have_text(["bearings.0.outer_clearance_um", "µm", "45", "30"])
    # Only differences: an unchanged field is not listed.
    expect(page.locator("#differences tbody tr", has_text="inner_clearance_um")).to_have_count(0)
    # a long differing description wraps: the run columns stay inside the panel
    panel = page.locator("#differences").bounding_box()
    header = page.locator("#differences thead th", has_text=f"run #{ids[1]}").bounding_box()
    assert panel is not None and header is not None
    assert header["x"] + header["width"] <= panel["x"] + panel["width"] + 1
    for name in ("ring_speed_ratio", "peak_pressures"):
        fig = page.locator(f'[data-figure="{name}"].drawn')
        fig.wait_for(timeout=30_000)
        assert fig.locator(".scatterlayer .trace").count() >= 2
    assert not page.js_errors, page.js_errors


def test_study_page_overlays_spectra(page, live_stack) -> None:  # type: ignore[no-untyped-def]
    """A parameter study started from the Studies page: two unbalance values of a reduced demo
    (put in the editor's draft), both runs finish, the overlaid spectra are drawn; each value
    names its engine build, and the page warns once the runs came from two builds."""
    page.goto(page.base + "/#/studies")
    page.evaluate("d => sessionStorage.setItem('ringwhirl.draft', JSON.stringify(d))",
                  reduced_demo(speeds=(60000.0,), settle=0.02, record=0.02))
    page.fill("#study-field", "rotor.disks.0.unbalance_gmm")
    page.fill("#study-values", "0.05, 0.4")
    page.fill("#study-name", "browser study")
    page.click("#submit-study")
    page.wait_for_url(re.compile(r".*#/studies/\d+$"), timeout=20_000)
    page.wait_for_selector("[data-figure=study_spectra].drawn", timeout=180_000)
    assert page.locator("[data-figure=study_spectra] .scatterlayer .trace").count() == 2
    # each value names the engine build that computed it; one build: no warning
    from worker.engine import engine_version

    builds = page.locator("#study-trend tbody tr td:last-child").all_inner_texts()
    assert builds == [engine_version()] * 2
    assert page.locator("#study-builds-differ").count() == 0
    Path("var/screenshots").mkdir(parents=True, exist_ok=True)
    page.screenshot(path="var/screenshots/study_page.png", full_page=True)
    # the second value's run as if a worker of another build had computed it
    study_id = int(page.url.rsplit("/", 1)[1])
    with urllib.request.urlopen(f"{page.base}/api/v1/studies/{study_id}") as r:
        second = json.load(r)["runs"][1]["id"]
    with session_factory(live_stack.env["RINGWHIRL_DATABASE_URL"])() as s:
        row = s.get(RunResultRow, second)
        assert row is not None
        row.summary = {**row.summary, "engine_builds": ["0ther0build0"]}
        s.commit()
    page.reload()
    warn = page.locator("#study-builds-differ")
    warn.wait_for(timeout=30_000)
    assert "2 engine builds" in warn.inner_text() and "0ther0build0" in warn.inner_text()
    builds = page.locator("#study-trend tbody tr td:last-child").all_inner_texts()
    assert builds == [engine_version(), "0ther0build0"]
    assert not page.js_errors, page.js_errors


def test_full_fidelity_run_shows_spike_free_peaks_and_film_temperatures(page) -> None:  # type: ignore[no-untyped-def]
    """A one-point full-fidelity run with film temperatures by heat balance, through the API
    and a real worker: the run page's speed-point table gains the p99 pressure, film
    temperature, settle and ring-speed-drift columns, filled with the summary's values."""
    import httpx

    from tests.engine.test_full_linear import design

    expect = sync_api.expect
    spec = design(0.1, settle=0.004, record=0.004, thermal="effective_temperature").model_dump()
    spec["operating"] = {"mode": "stepped", "speeds_rpm": [60000.0]}
    with httpx.Client(base_url=page.base, timeout=30) as client:
        d = client.post("/api/v1/designs", json={"spec": spec}).json()
        run = client.post(f"/api/v1/designs/{d['id']}/runs", json={}).json()
    page.goto(page.base + f"/#/runs/{run['id']}")
    expect(page.locator("#run-status")).to_have_text("succeeded", timeout=RUN_TIMEOUT_MS)
    table = page.locator("#speed-points")
    expect(table.locator("tbody tr")).to_have_count(1)
    heads = table.locator("thead th").all_inner_texts()
    for label in ("p99 p inner", "p99 p outer", "T inner film", "T outer film", "settled",
                  "ring speed drift"):
        assert any(label in t for t in heads), heads
    cells = table.locator("tbody td").all_inner_texts()
    settled = cells[next(k for k, t in enumerate(heads) if "settled" in t)]
    assert abs(float(settled) - 4.0) < 0.1, settled  # ms: the fixed settle_time_s
    drift = cells[next(k for k, t in enumerate(heads) if "ring speed drift" in t)].split(" / ")
    assert len(drift) == 2 and all(abs(float(x.replace("−", "-"))) < 100 for x in drift), drift
    i = next(k for k, t in enumerate(heads) if "T inner film" in t)
    t_in = [float(x) for x in cells[i].split(" / ")]
    sup = spec["bearings"][0]["supply_temperature_C"]
    assert len(t_in) == 2 and all(t > sup for t in t_in)  # heated above the supply
    assert not page.js_errors, page.js_errors


SPEEDS = (20000.0, 100000.0, 200000.0)


def _result(n: int) -> tuple[dict, dict[str, np.ndarray]]:
    """A made-up result of the first n of SPEEDS: what the run page's figures and tables read;
    the complete one (n = 3) also has the minimum films (one figure more)."""
    s = np.array(SPEEDS[:n])
    f = np.linspace(0.0, 4000.0, 81)
    per_bearing = {"ring_speed_ratio": 0.3 - s[:, None] / 2e6 * [1.0, 1.2],
                   "peak_pressure_inner_MPa": 1.0 + s[:, None] / 1e5 * [1.0, 1.1],
                   "peak_pressure_outer_MPa": 0.5 + s[:, None] / 1e5 * [1.0, 0.9]}
    if n == len(SPEEDS):
        per_bearing |= {"h_min_inner_um": 6.0 - s[:, None] / 1e5 * [1.0, 1.1],
                        "h_min_outer_um": 9.0 - s[:, None] / 1e5 * [1.0, 0.9]}
    arrays = {"speeds_rpm": s, "frequencies_Hz": f, **per_bearing,
              "cascade_compressor_mm_s": np.exp(-(((f - s[:, None] / 60.0) / 60.0) ** 2))}
    points = [{"speed_rpm": float(v), "h_min_inner_um": [5.0, 6.0],
               "peaks": [{"frequency_Hz": v / 60.0, "amplitude_mm_s": 1.0, "label": "1X",
                          "location": "compressor"},
                         {"frequency_Hz": v / 240.0, "amplitude_mm_s": 0.5,
                          "label": "inner_whirl", "location": "compressor"}],
               **{k: a[i].tolist() for k, a in per_bearing.items()}} for i, v in enumerate(s)]
    return {"speed_points": points, "bearings": ["compressor", "turbine"]}, arrays


def _seeded_run(stack, fan_out: bool = False):  # type: ignore[no-untyped-def]
    """A session on the stack's database and a queued run of SPEEDS nobody publishes (the test
    plays the worker)."""
    session = session_factory(stack.env["RINGWHIRL_DATABASE_URL"])()
    design = repo.add_design(session, "seeded run", reduced_demo(speeds=SPEEDS))
    return session, repo.add_run(session, design, "full", list(SPEEDS), fan_out=fan_out)


_PLOT_STATE = """el => ({mark: el._mark, points: el.data[0].y.length, x: el._fullLayout.xaxis.range,
    y: el._fullLayout.yaxis.range, hidden: el._fullData.find(t => t.name === '1X').visible,
    label: el.getAttribute('aria-label'), scrollY: window.scrollY,
    top: el.getBoundingClientRect().top})"""


def test_points_so_far_update_the_figures_in_place(page, live_stack) -> None:  # type: ignore[no-untyped-def]
    """A serial run's points so far, stored twice, then its complete result (with one figure
    more): the figures update in place. The cascade's div stays the same element, a zoom (mouse
    drag) and a hidden legend entry survive each update, the window does not scroll (the figure
    stays where it was in the viewport), the heading counts the points stored (which can lag
    the progress) and the page redraws when they are stored; every figure's aria-label is its
    own title."""
    expect = sync_api.expect
    session, run = _seeded_run(live_stack)
    with session:
        run = repo.claim(session, run.id, "browser-test", 300, 3)
        lease = repo.Lease.of(run)
        repo.store_result(session, run, *_result(1), complete=False, lease=lease)
        repo.heartbeat(session, lease, 1, 3, SPEEDS[1])
        page.goto(page.base + f"/#/runs/{run.id}")
        heading = page.locator("#results h2").first
        expect(heading).to_have_text("Figures (1 speed point computed so far)", timeout=20_000)
        for name in ("cascade_compressor", "ring_speed_ratio", "peak_pressures"):
            page.locator(f'[data-figure="{name}"].drawn').wait_for(timeout=20_000)
        cascade = page.locator("[data-figure=cascade_compressor]")
        assert cascade.get_attribute("aria-label") == \
            "Vibration velocity cascade, rotor, compressor end"
        assert page.locator("[data-figure=ring_speed_ratio]").get_attribute(
            "aria-label") == "Ring speed ratio"
        assert page.locator("[data-figure=peak_pressures]").get_attribute(
            "aria-label") == "Peak film pressure"
        page.evaluate("window.scrollTo(0, 200)")
        cascade.evaluate("el => { el._mark = 'kept'; }")
        box = cascade.locator(".nsewdrag").bounding_box()
        assert box is not None
        page.mouse.move(box["x"] + 0.2 * box["width"], box["y"] + 0.2 * box["height"])
        page.mouse.down()
        page.mouse.move(box["x"] + 0.5 * box["width"], box["y"] + 0.8 * box["height"], steps=8)
        page.mouse.up()
        cascade.locator(".legend .traces", has_text="1X").locator(".legendtoggle").click()
        page.wait_for_function(  # a legend click acts after the double-click delay
            "el => el._fullData.find(t => t.name === '1X').visible === 'legendonly'",
            arg=cascade.element_handle(), timeout=5_000)
        peaks = page.locator("#peaks")
        peaks.locator("input.filter").fill("1X")  # (kept when the points so far are redrawn)
        expect(peaks.locator("tbody tr")).to_have_count(1)
        page.evaluate("window.scrollTo(0, 200)")  # (the filter's focus may have scrolled)
        before = cascade.evaluate(_PLOT_STATE)
        assert before["scrollY"] == 200, before
        assert 500 < before["x"][0] < before["x"][1] < 3000, before  # zoomed in from 0–4000 Hz

        for n in (2, 3):
            if n == 2:  # progress runs ahead of the stored points (stored at most every 5 s):
                repo.heartbeat(session, lease, 2, 3, SPEEDS[2])  # the page keeps what is stored
                page.wait_for_function(  # (the progress polled)
                    "() => document.body.textContent.includes('current speed point: 200,000')",
                    timeout=20_000)
                expect(heading).to_have_text("Figures (1 speed point computed so far)")
            repo.store_result(session, run, *_result(n), complete=n == 3, lease=lease)
            if n == 3:
                repo.heartbeat(session, lease, 3, 3, None)
            if n == 3:
                repo.finish(session, lease, "succeeded")
            expect(heading).to_have_text("Figures" if n == 3 else
                                         "Figures (2 speed points computed so far)")
            page.wait_for_function(
                "n => document.querySelector('[data-figure=cascade_compressor]').data[0].y"
                ".length === n", arg=n, timeout=20_000)
            after = cascade.evaluate(_PLOT_STATE)
            assert abs(after["top"] - before["top"]) < 1, (n, before, after)  # in the viewport
            expected = {**before, "points": n, "top": after["top"]}
            if n == 3:  # the status line loses its cancel button: the browser's scroll
                expected["scrollY"] = after["scrollY"]  # anchoring keeps the figure in place
            assert after == expected, (n, before, after)
        page.locator("[data-figure=h_min].drawn").wait_for(timeout=20_000)  # a card added
        expect(page.locator("#speed-points tbody tr")).to_have_count(3)
        expect(peaks.locator("tbody tr")).to_have_count(3)  # the filter still on: 1X only
        assert peaks.locator("input.filter").input_value() == "1X"
        assert cascade.evaluate("el => el._mark") == "kept"
    assert not page.js_errors, page.js_errors


def test_fanned_out_run_while_assembling(page, live_stack) -> None:  # type: ignore[no-untyped-def]
    """A fanned-out run has a result only once assembled: while it assembles (its result
    stored, not yet marked succeeded) the page says so and shows no "so far" figures; once it
    has succeeded, its figures."""
    expect = sync_api.expect
    session, run = _seeded_run(live_stack, fan_out=True)
    with session:
        for i in range(len(SPEEDS)):  # the points end (their own results are not read here)
            point = repo.claim_point(session, run.id, i, "browser-test", 300, 3)
            assert point is not None
            repo.end_point(session, repo.PointLease.of(point), "succeeded")
        session.refresh(run)
        assembly = repo.take_assembly(session, run)
        assert assembly is not None
        repo.store_result(session, run, *_result(3), complete=True, lease=assembly)
        page.goto(page.base + f"/#/runs/{run.id}")
        expect(page.locator("#run-status")).to_have_text("assembling", timeout=20_000)
        expect(page.locator("#current-speed")).to_have_text("assembling the speed points' results…")
        expect(page.locator("#progress-text")).to_contain_text("3 of 3 speed points")
        page.wait_for_timeout(2500)  # polls while assembling draw nothing
        assert page.locator("#figures").count() == 0
        assert "so far" not in page.locator("#results").inner_text()
        repo.finish(session, assembly, "succeeded")
        expect(page.locator("#run-status")).to_have_text("succeeded", timeout=20_000)
        expect(page.locator("#results h2").first).to_have_text("Figures")
        page.locator("[data-figure=cascade_compressor].drawn").wait_for(timeout=20_000)
    assert not page.js_errors, page.js_errors


def test_run_page_says_when_the_housing_model_is_built(page, live_stack) -> None:  # type: ignore[no-untyped-def]
    """While the run's worker waits for another machine's build of its housing model, then
    builds one itself, the run page says so in place of the speed point (a first run of a
    housing geometry spends ~45 s there); once the run computes, the speed point."""
    expect = sync_api.expect
    session, run = _seeded_run(live_stack)
    with session:
        run = repo.claim(session, run.id, "browser-test", 300, 3)
        lease = repo.Lease.of(run)
        repo.heartbeat(session, lease, 0, len(SPEEDS), SPEEDS[0])
        repo.set_phase(session, lease, waiting_for("machine-a:1"))
        page.goto(page.base + f"/#/runs/{run.id}")
        speed = page.locator("#current-speed")
        expect(speed).to_have_text(waiting_for("machine-a:1") + "…", timeout=20_000)
        repo.set_phase(session, lease, BUILDING)
        expect(speed).to_have_text(BUILDING + "…", timeout=20_000)
        repo.set_phase(session, lease, None)
        expect(speed).to_have_text(re.compile(r"current speed point: 20.?000 rpm"),
                                   timeout=20_000)
        repo.finish(session, lease, "cancelled", "ended by the test")
    assert not page.js_errors, page.js_errors


@contextmanager
def _second_api(live_stack, folder: Path, fill=None) -> Iterator[str]:  # type: ignore[no-untyped-def]
    """A real second API process on its own SQLite file and Redis database (no worker listens
    there), its database filled by ``fill(session)`` first; its base URL."""
    import subprocess
    import sys

    from backend import devstack

    port = devstack.free_port()
    db_url = f"sqlite:///{folder / 'alone.db'}"
    env = dict(live_stack.env, RINGWHIRL_BROKER_URL=live_stack.broker_url.rsplit("/", 1)[0] + "/7",
               RINGWHIRL_DATABASE_URL=db_url, RINGWHIRL_VAR_DIR=str(folder))
    cli = [sys.executable, "-m", "backend.cli"]
    subprocess.run([*cli, "db", "upgrade"], env=env, cwd=ROOT, check=True, capture_output=True)
    if fill is not None:
        with session_factory(db_url)() as session:
            fill(session)
    api = subprocess.Popen([*cli, "serve", "--port", str(port)], env=env, cwd=ROOT,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{port}"
    try:
        devstack.wait_for(lambda: devstack.http_ok(base + "/health"), 60, "the second API")
        yield base
    finally:
        api.terminate()
        api.wait(timeout=20)


def test_with_no_worker_online_the_run_page_says_so(page, live_stack, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """An API whose broker has no worker (its own Redis database and SQLite file, a real
    second API process): a submitted run stays queued, and the run page and the top bar say
    that no worker is online (the run starts when one is), instead of waiting in silence."""
    with _second_api(live_stack, tmp_path) as base:
        req = urllib.request.Request(base + "/api/v1/designs", method="POST",
                                     data=json.dumps({"spec": reduced_demo()}).encode(),
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req) as r:
            design_id = json.load(r)["id"]
        req = urllib.request.Request(f"{base}/api/v1/designs/{design_id}/runs", method="POST",
                                     data=b"{}", headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req) as r:
            run_id = json.load(r)["id"]
        page.goto(f"{base}/#/runs/{run_id}")
        sync_api.expect(page.locator("#current-speed")).to_have_text(
            "waiting for a worker… No worker is online: the run starts when one is.",
            timeout=20_000)
        badge = page.locator("#health")
        sync_api.expect(badge).to_contain_text("no worker online", timeout=20_000)
        assert "warn" in (badge.get_attribute("class") or "")
        sync_api.expect(page.locator("#run-status")).to_have_text("queued")
    assert not page.js_errors, page.js_errors


def test_home_lists_the_newest_hundred_and_shows_more(page, live_stack, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """A database with 130 designs of one ended run each (a second API on its own SQLite file,
    filled directly): the home page lists the newest 100 designs and runs, says so, and "Show
    100 more" lists all 130, after which the line goes (the last page is shorter)."""
    expect = sync_api.expect

    def fill(session) -> None:  # type: ignore[no-untyped-def]
        for i in range(130):
            design = repo.add_design(session, f"paged design {i}", reduced_demo())
            run = repo.claim(session, repo.add_run(session, design, "quick", [2e4]).id,
                             "browser-test", 300, 3)
            assert run is not None
            repo.finish(session, repo.Lease.of(run), "failed", "ended by the test")

    with _second_api(live_stack, tmp_path, fill) as base:
        page.goto(base + "/#/")
        for what in ("designs", "runs"):
            rows = page.locator(f"#{what}-panel tbody tr")
            expect(rows).to_have_count(100, timeout=20_000)
            line = page.locator(f"#more-{what}-line")
            expect(line).to_contain_text(f"Showing the newest 100 {what} (the filter")
            page.locator(f"#more-{what}").click()
            expect(rows).to_have_count(130, timeout=20_000)
            expect(line).to_be_hidden()
        first = page.locator("#designs-panel tbody tr").first
        expect(first).to_contain_text("paged design 129")  # (newest first)
    assert not page.js_errors, page.js_errors


def test_top_bar_shows_the_workers_online(page, live_stack) -> None:  # type: ignore[no-untyped-def]
    """The top bar's badge: the API, the workers online (the stack's, and any extra one another
    test started and has not yet withdrawn) and the queue; its tooltip names each worker's
    engine."""
    page.goto(page.base + "/#/")
    badge = page.locator("#health")
    sync_api.expect(badge).to_have_text(
        re.compile(r"^API ok · [1-9]\d* workers? · \d+ queued$"), timeout=20_000)
    assert re.search(r"film threads, engine [0-9a-f]{12}", badge.get_attribute("title") or "")
    assert "ok" in (badge.get_attribute("class") or "")
    assert not page.js_errors, page.js_errors
