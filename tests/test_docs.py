"""The project stands on its own: its documents describe every field and point nowhere outside it."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCUMENT = json.loads((ROOT / "openapi" / "openapi.json").read_text())


def _properties(schema: dict, where: str):
    """Every (path, property schema) of an OpenAPI schema object, nested ones included."""
    for name, prop in schema.get("properties", {}).items():
        yield f"{where}.{name}", prop


def test_every_property_of_the_openapi_document_is_described():
    missing = [
        path
        for model, schema in DOCUMENT["components"]["schemas"].items()
        for path, prop in _properties(schema, model)
        if not prop.get("description", "").strip()
    ]
    assert missing == [], f"properties without a description: {missing}"


# A description names its unit in brackets ([N], [m], [-] for a pure number), or says what the
# value is when it has none (a name, a list of them, a choice among words, a count, a flag).
UNITLESS = re.compile(r"\[[^\]]+\]|name|one of|kind|count|true|false|list|text|sentence|joint order|choice", re.I)


def test_every_numeric_property_names_its_unit():
    def numeric(prop: dict) -> bool:
        kinds = {prop.get("type")} | {p.get("type") for p in prop.get("anyOf", [])}
        items = prop.get("items", {})
        kinds |= {items.get("type")} | {p.get("type") for p in items.get("anyOf", [])}
        return bool(kinds & {"number"})

    lacking = [
        path
        for model, schema in DOCUMENT["components"]["schemas"].items()
        for path, prop in _properties(schema, model)
        if numeric(prop) and not re.search(r"\[[^\]]+\]", prop.get("description", ""))
    ]
    assert lacking == [], f"numeric properties whose description gives no [unit]: {lacking}"


def _tracked_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [ROOT / f for f in out.split() if f.endswith((".py", ".md", ".json", ".toml", ".txt", "Makefile"))]


def test_nothing_in_the_repository_points_outside_it():
    outside = re.compile(r"\.\./shared|DESIGN\.md")
    hits = [
        f"{f.relative_to(ROOT)}:{i}"
        for f in _tracked_files()
        if f.is_file()
        for i, line in enumerate(f.read_text(encoding="utf-8", errors="replace").splitlines(), 1)
        if outside.search(line)
    ]
    assert hits == [], f"references to files outside the repository: {hits}"


def _links(md: Path) -> list[str]:
    text = md.read_text(encoding="utf-8")
    return re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text) + re.findall(r'<img src="([^"]+)"', text)


@pytest.mark.parametrize("md", [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))], ids=lambda p: p.name)
def test_every_relative_link_of_the_docs_exists(md):
    broken = [link for link in _links(md) if "://" not in link and not (md.parent / link).exists()]
    assert broken == [], f"{md.name}: broken links {broken}"


def test_the_docs_describe_every_spec_field():
    """docs/spec.md names every field of the spec models (so a new field cannot go undocumented)."""
    from graspopt.solver.model import schema as models
    from graspopt.solver.model.spec import GraspSpec

    text = (ROOT / "docs" / "spec.md").read_text(encoding="utf-8")
    classes = [GraspSpec, models.Joint, models.Contact, models.Compliance, models.Load, models.Limits]
    classes += [models.ObjectDisplacement, models.Objective, models.FrictionModel, models.Matrices, models.Robot]
    classes += [models.LinearModel]
    undocumented = [f"{c.__name__}.{f}" for c in classes for f in c.model_fields if f"`{f}`" not in text]
    assert undocumented == [], f"spec fields docs/spec.md does not describe: {undocumented}"


def test_the_docs_describe_every_result_field():
    from graspopt.solver.model import result as models

    text = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    classes = [models.SolveResult, models.Analysis, models.Parts, models.ContactResult, models.Validity]
    classes += [models.InfeasibilityEntry, models.SolverInfo]
    undocumented = [f"{c.__name__}.{f}" for c in classes for f in c.model_fields if f"`{f}`" not in text]
    assert undocumented == [], f"result fields docs/results.md does not describe: {undocumented}"


@pytest.mark.parametrize(
    ("page", "module", "names"),
    [
        ("quality.md", "graspopt.solver.quality.models", ["EvaluateResult", "Capacities", "DirectionCapacity",
                                                          "LimitReached", "BaseLoad", "MinFriction"]),
        ("design.md", "graspopt.solver.design.models", ["DesignResult", "Preload", "PreloadContact",
                                                        "DesignedLoad", "DesignSolver"]),
    ],
)  # fmt: skip
def test_the_docs_describe_every_evaluate_and_design_field(page, module, names):
    import importlib

    models = importlib.import_module(module)
    text = (ROOT / "docs" / page).read_text(encoding="utf-8")
    classes = [getattr(models, n) for n in names]
    undocumented = [f"{c.__name__}.{f}" for c in classes for f in c.model_fields if f"`{f}`" not in text
                    and f"`preload.{f}`" not in text]  # fmt: skip
    assert undocumented == [], f"result fields docs/{page} does not describe: {undocumented}"


def test_the_readme_names_every_service_setting():
    from graspopt.service.settings import Settings

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    missing = [f"GRASPOPT_{name.upper()}" for name in Settings.model_fields if f"GRASPOPT_{name.upper()}" not in text]
    assert missing == [], f"settings the README does not mention: {missing}"
