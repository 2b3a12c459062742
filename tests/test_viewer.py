"""The viewer page in a real browser: headless Chromium (the system's) against a real `graspopt serve`.

Runs wherever a Chromium executable is found (``GRASPOPT_CHROMIUM``, or ``chromium`` /
``chromium-browser`` / ``google-chrome`` on the PATH); `.ci/run` installs Debian's.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from graspopt.solver.model.examples import example

playwright_api = pytest.importorskip("playwright.sync_api")

CHROMIUM = os.environ.get("GRASPOPT_CHROMIUM") or next(
    (p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None
)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium executable (apt-get install chromium)")


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    with playwright_api.sync_playwright() as p:
        # --no-sandbox: CI runs as root; SwiftShader: WebGL (the 3D view) without a GPU
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--enable-unsafe-swiftshader"])
        yield b
        b.close()


@pytest.fixture()
def page(browser, server):
    """A page whose every request outside the service is refused and recorded (the network cut off)."""
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    page.outside = []

    def route(r):
        if r.request.url.startswith(server):
            r.continue_()
        else:
            page.outside.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.errors = []  # uncaught exceptions, console errors (a CSP refusal is one) and CSP violations
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    page.on(  # a 4xx the page asked for is its answer, not an error of the page
        "console",
        lambda m: m.type == "error" and not m.text.startswith("Failed to load resource") and page.errors.append(m.text),
    )
    page.add_init_script(
        "document.addEventListener('securitypolicyviolation', e => console.error('CSP: ' + e.violatedDirective))"
    )
    yield page
    context.close()


def _ready(page) -> None:
    page.wait_for_selector("body[data-ready=true]", timeout=30_000)


def test_an_example_shows_the_services_verdict_table_and_scene(page, server, tmp_path):
    page.goto(f"{server}/viewer?example=paper-4.4")
    _ready(page)
    want = httpx.post(f"{server}/v1/solve", json=example("paper-4.4"), timeout=30).json()
    # paper-4.4's answer leaves the linear model (j1 moves 1.03 rad): the headline says so first,
    # in the warning colour, as the CLI table does
    assert not want["validity"]["linear_model_ok"]
    assert page.inner_text("#verdict") == f"OUTSIDE THE LINEAR MODEL, {want['status']}, holds"
    assert page.get_attribute("#verdict", "class") == "outside"
    assert page.evaluate("() => document.querySelectorAll('[id]').length") == page.evaluate(
        "() => new Set([...document.querySelectorAll('[id]')].map(e => e.id)).size"
    ), "two elements share an id"
    assert page.inner_text("#message") == want["message"]
    rows = page.eval_on_selector_all("#contacts tbody tr", "rs => rs.map(r => [...r.cells].map(c => c.textContent))")
    assert [r[0] for r in rows] == [c["name"] for c in want["contacts"]]
    for row, c in zip(rows, want["contacts"], strict=True):
        for shown, value in zip(row[1:], (c["normal_force"], c["tangential_force"], c["margin"]), strict=True):
            assert float(shown) == pytest.approx(value, rel=1e-3, abs=1e-9)
    joints = page.eval_on_selector_all("#joints tbody tr", "rs => rs.map(r => [...r.cells].map(c => c.textContent))")
    assert [float(x[1]) for x in joints] == pytest.approx(want["joint_displacement"], rel=1e-3)
    assert [float(x[2]) for x in joints] == pytest.approx(want["joint_motion"], rel=1e-3)
    assert page.locator("#warnings li").count() == len(want["validity"]["warnings"]) > 0
    # the 3D scene: plotly drew the limbs, cones, forces and contacts (WebGL canvas), with a scale
    traces = page.evaluate("() => document.getElementById('view3d').data.map(t => t.name)")
    assert {"limbs", "friction cones", "total contact force", "contacts"} <= set(traces)
    assert page.locator("#view3d canvas").count() > 0
    assert "1 cm =" in page.inner_text("#scale")
    page.screenshot(path=str(tmp_path / "viewer.png"))
    assert page.outside == [] and page.errors == []


def test_a_malformed_spec_shows_the_field_named_message(page, server):
    page.goto(f"{server}/viewer")
    _ready(page)
    bad = example("paper-4.4")
    bad["contacts"][0]["normal"] = [0, 0, 0]
    page.fill("#spec", httpx.Request("POST", server, json=bad).content.decode())
    page.click("#solve")
    page.wait_for_selector("#error:not([hidden])")
    assert page.inner_text("#error") == "422: contacts[0].normal: must be a non-zero vector"
    page.fill("#spec", "{not json")
    page.click("#solve")
    # selectors, not wait_for_function: that evaluates a string, which the page's CSP refuses
    page.wait_for_selector("#error:has-text('The spec is not valid JSON')")
    assert page.outside == [] and page.errors == []


@pytest.mark.parametrize("name", [".", "..", "nope"])
def test_a_link_to_no_example_says_so(page, server, name):
    page.goto(f"{server}/viewer?example={name}")
    _ready(page)
    page.wait_for_selector("#error:not([hidden])")
    assert page.inner_text("#error").startswith(f"no example '{name}'; known: allegro-fingertip")
    assert page.outside == [] and page.errors == []


def test_choosing_an_example_solves_it_and_gives_a_link_to_share(page, server):
    page.goto(f"{server}/")  # the root leads to the viewer
    _ready(page)
    assert page.url == f"{server}/viewer"
    page.select_option("#example", "paper-4.1")
    page.wait_for_url(f"{server}/viewer?example=paper-4.1")
    page.wait_for_selector("#verdict:has-text('does NOT hold')")
    assert page.locator("#contacts td.negative").count() > 0  # the slipping contacts stand out
    assert page.outside == [] and page.errors == []


def test_a_urdf_hand_is_drawn_link_to_link(page, server):
    page.goto(f"{server}/viewer?example=allegro-power")
    _ready(page)
    drawn = httpx.post(f"{server}/v1/scene", json=example("allegro-power"), timeout=60).json()
    traces = page.evaluate(
        "() => Object.fromEntries(document.getElementById('view3d').data.map(t => [t.name, t.x.length]))"
    )
    assert traces["limbs"] == 3 * len(drawn["limbs"]) > 0  # each segment: two points and a gap
    assert traces["joints"] == len(drawn["joints"]) == 16
    assert page.locator("#contacts tbody tr").count() == len(drawn["contacts"])
    assert page.outside == [] and page.errors == []


def test_a_mujoco_scenes_grasp_is_drawn_contact_by_contact(page, server, tmp_path):
    """The matrix form the MuJoCo bridge writes has contact positions and no joint positions: the
    viewer draws the contacts and their cones, no limbs, and the joints' Δq in the table."""
    page.goto(f"{server}/viewer?example=mujoco-three-finger-box")
    _ready(page)
    traces = page.evaluate(
        "() => Object.fromEntries(document.getElementById('view3d').data.map(t => [t.name, t.x.length]))"
    )
    assert traces["contacts"] == 3 and "limbs" not in traces and "friction cones" in traces
    assert page.inner_text("#verdict") == "optimal, holds"
    assert page.locator("#joints tbody tr").count() == 9
    page.screenshot(path=str(tmp_path / "viewer.png"))
    assert page.outside == [] and page.errors == []


@pytest.mark.parametrize("path", ["/docs", "/redoc"])
def test_the_offline_docs_work_under_the_security_policy(page, server, path, tmp_path):
    answer = page.goto(f"{server}{path}")
    headers = answer.headers
    assert "frame-ancestors 'none'" in headers["content-security-policy"] and headers["x-frame-options"] == "DENY"
    # each renders the service's operations from /openapi.json with its own scripts
    page.wait_for_selector(
        ".opblock-summary-path" if path == "/docs" else "text=The best contact forces the joints can reach",
        timeout=30_000,
    )
    page.screenshot(path=str(tmp_path / "docs.png"))
    # ReDoc's bundle asks for its own logo from its makers' site: the policy refuses that (and
    # only that), so the page loads nothing from outside
    refused = [e for e in page.errors if "cdn.redoc.ly" in e or e == "CSP: img-src"]
    assert page.outside == [] and [e for e in page.errors if e not in refused] == []
    assert all("img-src" in e for e in refused) and (path == "/redoc" or not refused)


def test_the_viewer_cannot_be_framed_and_its_policy_is_strict(server):
    r = httpx.get(f"{server}/viewer")
    policy = r.headers["content-security-policy"]
    assert "script-src 'self';" in policy and "unsafe-eval" not in policy and "frame-ancestors 'none'" in policy
    assert r.headers["x-content-type-options"] == "nosniff" and r.headers["x-frame-options"] == "DENY"


def test_the_page_and_its_own_assets_name_no_outside_address(server):
    here = Path(__file__).resolve().parent.parent / "service" / "viewer"
    for name in ("index.html", "viewer.js", "viewer.css"):
        text = (here / name).read_text(encoding="utf-8")
        assert "http://" not in text and "https://" not in text and "//cdn" not in text, name
    for path in ("/viewer", "/viewer/assets/viewer.js", "/viewer/assets/plotly.min.js", "/viewer/assets/viewer.css"):
        assert httpx.get(f"{server}{path}", timeout=30).status_code == 200, path
    assert httpx.get(f"{server}/viewer/assets/nothing.js", timeout=30).status_code == 404
