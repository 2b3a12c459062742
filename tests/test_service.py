"""The REST service: TestClient for the contract, a real uvicorn for HTTP (schemathesis: test_contract.py)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import numpy as np
import pytest
from fastapi import APIRouter, Request, Response
from fastapi.testclient import TestClient
from graspopt import solver
from graspopt.service.app import app, create_app
from graspopt.service.settings import Settings
from graspopt.solver.model.examples import example, example_names
from graspopt.solver.model.result import Analysis, SolveResult

from tests.strategies import edited

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    with TestClient(app) as c:
        yield c


def _bad(path: str, value) -> dict:
    return edited(example("paper-4.4"), path, value)


# --- the contract (TestClient) --------------------------------------------------


def test_healthz(client):
    r = client.get("/healthz")
    assert r.status_code == 200
    assert r.json()["status"] == "ok"


def test_solve_answers_what_the_python_api_answers(client):
    spec = example("paper-4.4")
    r = client.post("/v1/solve", json=spec)
    assert r.status_code == 200
    body = r.json()
    SolveResult.model_validate(body)
    api = solver.solve(spec)
    assert body["status"] == api["status"] == "optimal"
    assert body["t"] == pytest.approx(api["t"], abs=1e-7)


def test_analyse_and_examples(client):
    r = client.post("/v1/analyse", json=example("paper-4.3"))
    assert r.status_code == 200
    a = Analysis.model_validate(r.json())
    assert (a.e, a.p) == (2, 4)
    assert client.get("/v1/examples").json() == [n for n in example_names() if n != "bad-normal"]
    assert client.get("/v1/examples/paper-4.1").json() == example("paper-4.1")
    for name in ("paper-9", "bad-normal"):  # the malformed one is the CLI's: an answer here is a spec
        r = client.get(f"/v1/examples/{name}")
        assert r.status_code == 404
        assert r.json()["errors"][0]["field"] == "name"


def test_a_larger_grasp_goes_through_the_thread_pool_and_answers(client):
    from graspopt.bench.grasps import random_grasp

    spec = random_grasp(20, seed=3)  # over inline_max_contacts
    r = client.post("/v1/solve", json=spec)
    assert r.status_code == 200
    assert r.json()["analysis"]["l"] == sum(3 if c["model"] == "hard_finger" else 4 for c in spec["contacts"])


def test_solver_states_are_results_not_errors(client):
    r = client.post("/v1/solve", json=example("paper-4.1"))
    assert r.status_code == 200 and r.json()["holds"] is False
    r = client.post("/v1/solve", json=example("paper-4.1") | {"limits": {"normal_force": [0.0, 2.0]}})
    assert r.status_code == 200 and r.json()["status"] == "infeasible"


def _cycle() -> dict:
    spec = _bad("joints.0.parent", "j3")
    return spec


def _huge() -> dict:
    spec = example("paper-4.4")
    spec["contacts"] = [spec["contacts"][0] | {"name": f"c{i}"} for i in range(3000)]
    return spec


def _nonpd() -> dict:
    spec = example("paper-4.4")
    spec["stiffness_matrix"] = (-np.eye(12)).tolist()
    return spec


@pytest.mark.parametrize(
    ("spec", "status", "field", "message"),
    [
        (_bad("contacts.0.normal", [0, 0, 0]), 422, "contacts[0].normal", "must be a non-zero vector"),
        (
            _bad("contacts.1.link", "thumb"),
            422,
            "contacts[1].link",
            "no link 'thumb': a link is named by the joint that moves it (joints: j1, j2, j3), or null for the base",
        ),
        (_cycle(), 422, "joints[0].parent", "joint tree has a cycle through 'j1'"),
        (_nonpd(), 422, "stiffness_matrix", "must be positive definite"),
        (_bad("current_forces", [0.0] * 5), 422, "current_forces", "expected 12 components (l), got 5"),
        (_huge(), 413, "contacts", "List should have at most 256 items after validation, not 3000"),
        (example("paper-4.4") | {"solver": "osqp"}, 422, "solver", "solver 'osqp' takes linear constraints only"),
    ],
)
def test_malformed_specs_get_4xx_naming_the_field(client, spec, status, field, message):
    r = client.post("/v1/solve", json=spec)
    assert r.status_code == status
    errors = r.json()["errors"]
    assert any(e["field"] == field and e["message"].startswith(message) for e in errors), errors
    assert client.get("/healthz").status_code == 200


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
def test_non_finite_numbers_get_422(client, token):
    text = json.dumps(example("paper-4.4")).replace('"force": [0, 0, -9.81]', f'"force": [0, 0, {token}]')
    r = client.post("/v1/solve", content=text, headers={"content-type": "application/json"})
    assert r.status_code == 422
    (err,) = r.json()["errors"]  # the field, as a planner's json.dumps wrote it there
    assert err["field"] == "load.force[2]" and err["message"].startswith(f"{token} is not a number")


def test_a_non_finite_number_in_a_wrapped_spec_names_its_path(client):
    text = json.dumps({"spec": example("paper-4.4")}).replace('"moment": [0, 0, 0]', '"moment": [0, NaN, 0]')
    r = client.post("/v1/evaluate", content=text, headers={"content-type": "application/json"})
    assert r.status_code == 422
    (err,) = r.json()["errors"]
    assert err["field"] == "spec.load.moment[1]" and err["message"].startswith("NaN is not a number")


def test_a_body_that_is_not_json_gets_422(client):
    r = client.post("/v1/solve", content=b"{not json", headers={"content-type": "application/json"})
    assert r.status_code == 422
    (err,) = r.json()["errors"]
    assert err["field"] == "body" and err["message"].startswith("not valid JSON")


def test_an_oversized_body_gets_413_and_the_service_keeps_answering():
    with TestClient(create_app(Settings(max_body_bytes=1024, access_log=False))) as small:
        r = small.post("/v1/solve", json=example("paper-4.4"))  # ~1.4 kB
        assert r.status_code == 413
        assert r.json()["errors"][0] == {"field": "body", "message": "larger than 1024 bytes"}
        # streamed without a Content-Length, the limit holds as the body arrives
        chunks = iter([json.dumps(example("paper-4.4")).encode()[i : i + 256] for i in range(0, 1600, 256)])
        r = small.post("/v1/solve", content=chunks, headers={"content-type": "application/json"})
        assert r.status_code == 413
        assert small.get("/healthz").status_code == 200


def test_batch_of_fifty_mixed_specs(client):
    good = [example(n) for n in ("paper-4.1", "paper-4.2", "paper-4.3", "paper-4.4")]
    bad = [_bad("contacts.0.normal", [0, 0, 0]), {"contacts": []}, {"nonsense": 1}]
    specs = [(good + bad)[i % 7] for i in range(50)]
    r = client.post("/v1/solve/batch", json={"specs": specs})
    assert r.status_code == 200
    results = r.json()["results"]
    assert len(results) == 50
    for i, entry in enumerate(results):
        if i % 7 < 4:
            assert SolveResult.model_validate(entry).name == good[i % 7]["name"]
        else:
            assert entry["status_code"] == 422 and entry["error"]["errors"]


def test_batch_size_is_limited():
    with TestClient(create_app(Settings(max_batch=3, access_log=False))) as c:
        r = c.post("/v1/solve/batch", json={"specs": [example("paper-4.1")] * 4})
        assert r.status_code == 413
        assert r.json()["errors"] == [{"field": "specs", "message": "at most 3 specs, got 4"}]


def _same_evaluation(http: dict, api: dict) -> None:
    for got, want in ((http, api), (http["internal"], api["internal"])):
        assert got["base_load_held"] == want["base_load_held"] and got["score"] == pytest.approx(want["score"])
        assert [d["capacity"] for d in got["directions"]] == pytest.approx([d["capacity"] for d in want["directions"]])


def test_evaluate_answers_what_the_python_api_answers(client):
    from graspopt.solver.quality import evaluate
    from graspopt.solver.quality.models import EvaluateResult

    spec = example("paper-4.4")
    r = client.post("/v1/evaluate", json={"spec": spec, "min_friction": True})
    assert r.status_code == 200
    EvaluateResult.model_validate(r.json())
    _same_evaluation(r.json(), evaluate(spec, min_friction=True))
    assert r.json()["min_friction"]["scale"] == evaluate(spec, min_friction=True)["min_friction"]["scale"]
    sampled = client.post("/v1/evaluate", json={"spec": spec, "directions": {"sample": 4, "seed": 1}}).json()
    assert [d["name"] for d in sampled["directions"]] == [f"sample {k}" for k in range(4)]


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"spec": _bad("contacts.0.normal", [0, 0, 0])}, "spec.contacts[0].normal"),
        ({"spec": example("paper-4.4"), "directions": "sideways"}, "directions"),
        ({"spec": example("paper-4.4"), "directions": [[1, 0, 0]]}, "directions[0]"),
        ({"spec": example("paper-4.4"), "min_friction": "yes"}, "min_friction"),
        ({"spec": example("paper-4.4"), "colour": 1}, "body"),
        ([1, 2], "body"),
    ],
)
def test_evaluate_refuses_bad_bodies_naming_the_field(client, body, field):
    r = client.post("/v1/evaluate", json=body)
    assert r.status_code == 422
    assert r.json()["errors"][0]["field"] == field


def test_evaluate_batch_ranks_candidates_and_keeps_bad_ones_apart(client):
    from graspopt.solver.quality import evaluate

    specs = [example("paper-4.1-preloaded"), {"contacts": []}, example("paper-4.4")]
    r = client.post("/v1/evaluate/batch", json={"specs": specs, "directions": "axes"})
    assert r.status_code == 200
    first, bad, last = r.json()["results"]
    _same_evaluation(first, evaluate(specs[0]))
    _same_evaluation(last, evaluate(specs[2]))
    assert bad["status_code"] == 422 and bad["error"]["errors"][0]["field"].startswith("spec")
    r = client.post("/v1/evaluate/batch", json={"specs": specs, "directions": {"sample": 0}})
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "directions"


def test_design_answers_what_the_python_api_answers(client):
    from graspopt.solver.design import design_preload
    from graspopt.solver.design.models import DesignResult

    body = {"spec": example("paper-4.1"), "loads": {"weight": 9.81, "sample": 6, "seed": 3}}
    r = client.post("/v1/design", json=body)
    assert r.status_code == 200
    got, want = DesignResult.model_validate(r.json()), design_preload(body["spec"], body["loads"])
    assert got.worst_margin == pytest.approx(want["worst_margin"]) and got.hardest_load == want["hardest_load"]
    assert got.preload is not None and got.preload.forces == pytest.approx(want["preload"]["forces"], abs=1e-9)


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"spec": _bad("contacts.0.normal", [0, 0, 0]), "loads": [[0] * 6]}, "spec.contacts[0].normal"),
        ({"spec": example("paper-4.1"), "loads": {"weight": 0, "sample": 3}}, "loads.weight"),
        ({"spec": example("paper-4.1"), "loads": [[0] * 6], "objective": "cheap"}, "objective"),
        ({"spec": example("paper-4.1"), "loads": [[0] * 6], "objective": "min_preload"}, "margin"),
        ({"spec": example("paper-4.1")}, "body"),
    ],
)
def test_design_refuses_bad_bodies_naming_the_field(client, body, field):
    r = client.post("/v1/design", json=body)
    assert r.status_code == 422
    assert r.json()["errors"][0]["field"] == field


def test_scene_gives_contacts_joints_and_limbs(client):
    from graspopt.solver.model.result import Scene

    r = client.post("/v1/scene", json=example("paper-4.4"))
    assert r.status_code == 200
    drawn = Scene.model_validate(r.json())
    assert [c.name for c in drawn.contacts] == ["c1", "c2", "c3"] and len(drawn.joints) == 3
    assert len(drawn.limbs) == 4  # j1-j2, j2-j3, and the contacts on links 1 and 3
    for c in drawn.contacts:
        assert np.linalg.norm(c.normal) == pytest.approx(1.0)
    from tests.test_spec import matrix_form

    r = client.post("/v1/scene", json=matrix_form())
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "matrices"


def test_a_batch_split_over_the_workers_keeps_its_order_and_its_size_limit():
    specs = [example("paper-4.4") | {"name": f"n{k}"} for k in range(7)] + [{"contacts": []}]
    with TestClient(create_app(Settings(compute_processes=3, access_log=False))) as c:
        r = c.post("/v1/solve/batch", json={"specs": specs})
        assert r.status_code == 200
        names = [e.get("name") for e in r.json()["results"]]
        assert names == [f"n{k}" for k in range(7)] + [None]
        assert c.post("/v1/solve/batch", json={"specs": []}).json() == {"results": []}
    with TestClient(create_app(Settings(max_response_bytes=20_000, access_log=False))) as c:
        r = c.post("/v1/solve/batch", json={"specs": specs})
        assert r.status_code == 413 and r.json()["errors"][0]["message"].startswith("the results would take")


def test_committed_openapi_is_what_the_app_serves(client):
    committed = json.loads((ROOT / "openapi" / "openapi.json").read_text())
    assert committed == client.get("/openapi.json").json(), "run `make openapi` and commit the result"


# --- over real HTTP ----------------------------------------------------------------


def test_real_server_gives_the_clis_answer(server):
    spec = example("paper-4.2")
    http = httpx.post(f"{server}/v1/solve", json=spec, timeout=30).json()
    cli = subprocess.run(
        [sys.executable, "-m", "graspopt.cli", "solve", "-"],
        input=json.dumps(spec),
        capture_output=True,
        text=True,
        timeout=120,
    )
    cli_result = json.loads(cli.stdout)
    assert http["status"] == cli_result["status"]
    assert http["t"] == pytest.approx(cli_result["t"], abs=1e-7)
    assert http["joint_displacement"] == pytest.approx(cli_result["joint_displacement"], abs=1e-7)


def test_real_server_batch_and_errors(server):
    specs = [example("paper-4.4"), {"contacts": "no"}] * 25
    r = httpx.post(f"{server}/v1/solve/batch", json={"specs": specs}, timeout=60)
    assert r.status_code == 200 and len(r.json()["results"]) == 50
    r = httpx.post(f"{server}/v1/solve", content=b"\x00\x01", headers={"content-type": "application/json"})
    assert r.status_code == 422
    assert httpx.get(f"{server}/healthz").status_code == 200


def test_the_documentation_pages_work_offline(client):
    for page in ("/docs", "/redoc"):
        html = client.get(page).text
        assert "://" not in html, f"{page} refers to an outside address"
        assets = re.findall(r'(?:src|href)="(/[^"]+)"', html)
        assert assets, page
        for asset in assets:
            assert client.get(asset).status_code == 200, asset


@pytest.mark.parametrize(
    "kind", ["text/plain", "application/x-www-form-urlencoded", "multipart/form-data; boundary=x", None]
)
def test_a_body_not_declared_json_gets_415_before_any_work(server, kind):
    """What a cross-site HTML form can send (or no type at all) starts no computation."""
    headers = {} if kind is None else {"content-type": kind}
    for path in ("/v1/solve", "/v1/evaluate", "/v1/plot", "/v1/solve/batch"):
        r = httpx.post(f"{server}{path}", content=json.dumps(example("paper-4.4")), headers=headers, timeout=30)
        assert r.status_code == 415, (path, r.text)
        (err,) = r.json()["errors"]
        assert err["field"] == "content-type" and err["message"].startswith("must be application/json")
    charset = {"content-type": "application/json; charset=utf-8"}
    assert (
        httpx.post(f"{server}/v1/solve", content=json.dumps(example("paper-4.4")), headers=charset).status_code == 200
    )


def test_every_answer_carries_the_security_headers(server):
    answers = [
        httpx.get(f"{server}/healthz"),
        httpx.post(f"{server}/v1/plot", json=example("paper-4.2"), timeout=60),
        httpx.post(f"{server}/v1/solve", content=b"{}", headers={"content-type": "text/plain"}),
        httpx.get(f"{server}/viewer"),
        httpx.get(f"{server}/docs"),
    ]
    assert answers[1].headers["content-type"].startswith("image/svg+xml")
    for r in answers:
        assert r.headers["x-content-type-options"] == "nosniff" and r.headers["x-frame-options"] == "DENY", r.url
        assert "frame-ancestors 'none'" in r.headers["content-security-policy"], r.url
    # a plot opened on its own runs nothing; a page runs its own files and inline scripts by hash
    assert answers[1].headers["content-security-policy"].startswith("default-src 'none'")
    assert "script-src 'self' 'sha256-" in answers[4].headers["content-security-policy"]


def test_evaluate_and_design_take_a_bare_spec_as_solve_does(client):
    """A newcomer posts the spec itself, as to /v1/solve: the options go in the query."""
    from graspopt.solver.design import design_preload
    from graspopt.solver.quality import evaluate

    spec = example("paper-4.1-preloaded")
    r = client.post("/v1/evaluate", json=spec)
    assert r.status_code == 200, r.text
    _same_evaluation(r.json(), evaluate(spec))
    r = client.post(
        "/v1/evaluate", params={"min_friction": "true", "directions": '{"sample": 3, "seed": 2}'}, json=spec
    )
    assert r.status_code == 200 and r.json()["min_friction"] is not None
    assert [d["name"] for d in r.json()["directions"]] == [f"sample {k}" for k in range(3)]
    loads = [[0, 0, -9.81, 0, 0, 0], [0, 1, -9.81, 0, 0, 0]]
    r = client.post("/v1/design", params={"loads": json.dumps(loads)}, json=spec)
    assert r.status_code == 200, r.text
    assert r.json()["worst_margin"] == pytest.approx(design_preload(spec, loads)["worst_margin"], rel=1e-9)
    # a bare spec's errors are the spec's own fields; options in both places are refused
    r = client.post("/v1/evaluate", json=_bad("contacts.0.normal", [0, 0, 0]))
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "contacts[0].normal"
    r = client.post("/v1/evaluate", params={"min_friction": "true"}, json={"spec": spec})
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "min_friction"
    r = client.post("/v1/design", json=spec)
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "loads"
    r = client.post("/v1/design", params={"loads": "[[0, 0"}, json=spec)
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "loads"


# --- readiness and the quick routes ------------------------------------------------


def test_readyz_answers_503_until_the_workers_have_started():
    """Readiness follows the worker processes' start-up tasks (a real pool): not ready just after
    they are scheduled, ready once each has answered."""
    import time

    from graspopt.service import compute

    c = compute.create(Settings(compute_processes=2))
    try:
        assert c.ready  # nothing scheduled: nothing to wait for
        c.warm()
        assert not c.ready  # a spawned worker imports for a second or more
        deadline = time.monotonic() + 120
        while not c.ready and time.monotonic() < deadline:
            time.sleep(0.1)
        assert c.ready
    finally:
        c.close()
    with TestClient(create_app(Settings(compute_processes=1))) as tc:
        first = tc.get("/readyz")
        assert first.status_code in (200, 503) and first.json()["status"] in ("ready", "starting")
        deadline = time.monotonic() + 120
        while tc.get("/readyz").status_code != 200 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert tc.get("/readyz").json() == {"status": "ready", "version": tc.get("/healthz").json()["version"]}


def _untimed(body: dict) -> dict:
    return {k: _untimed(v) if isinstance(v, dict) else v for k, v in body.items() if not k.endswith("time_s")}


@pytest.mark.parametrize(
    "path, spelt",
    [
        ("/v1/solve", "?bases=false&frame=world"),
        ("/v1/solve/batch", "?bases=false"),
        ("/v1/evaluate", "?directions=axes"),
    ],
)
def test_a_request_without_a_query_is_answered_as_with_the_defaults_spelt_out(client, path, spelt):
    """The quick routes call the endpoint with the query's defaults when there is no query: the
    answer is the one FastAPI's own handler gives with the defaults given explicitly."""
    spec = example("paper-4.4")
    body = {"specs": [spec, {"contacts": 3}]} if path.endswith("batch") else spec
    quick, full = client.post(path, json=body), client.post(path + spelt, json=body)
    assert quick.status_code == full.status_code == 200
    assert quick.headers["content-type"] == full.headers["content-type"]
    if path.endswith("batch"):
        assert [_untimed(r) for r in quick.json()["results"]] == [_untimed(r) for r in full.json()["results"]]
    else:
        assert _untimed(quick.json()) == _untimed(full.json())


def test_a_bad_query_is_still_refused_by_fastapi(client):
    r = client.post("/v1/solve?frame=sideways", json=example("paper-4.4"))
    assert r.status_code == 422
    assert any("frame" in e["field"] for e in r.json()["errors"]), r.json()


def test_only_endpoints_that_answer_a_response_take_the_quick_path():
    from graspopt.service.routes import solve
    from graspopt.service.routes.shared import api_router

    assert solve.router.routes[1].get_route_handler().__name__ == "quick"
    r: APIRouter = api_router()

    @r.post("/dict")
    async def gives_a_dict(request: Request) -> dict:
        return {}

    @r.post("/response")
    async def gives_a_response(request: Request, flag: bool = False) -> Response:
        return Response(b"{}")

    @r.post("/plain")
    def plain(request: Request) -> Response:
        return Response(b"{}")

    handlers = {route.path: route.get_route_handler().__name__ for route in r.routes}
    assert handlers["/response"] == "quick" and handlers["/dict"] != "quick" and handlers["/plain"] != "quick"


def test_a_method_a_path_does_not_take_is_405_with_allow(server):
    """RFC 9110: a 405 names the methods the resource takes; a POST to a GET resource is a 405 too,
    not the JSON-body guard's 415 (that guards the routes that take a body)."""
    for method, path, allowed in (("TRACE", "/v1/solve", "POST"), ("POST", "/v1/examples", "GET"),
                                  ("DELETE", "/healthz", "GET"), ("POST", "/v1/examples/paper-4.1", "GET")):  # fmt: skip
        r = httpx.request(method, f"{server}{path}")
        assert r.status_code == 405 and r.headers["allow"] == allowed, (method, path, r.status_code)
        assert r.json()["errors"] == [
            {"field": "method", "message": f"{method} is not allowed on {path}; allowed: {allowed}"}
        ]
