"""The synthesis example (examples/synthesis.py, docs/synthesis.md): it runs, climbs the active
margin from slipping to holding, shows the all-internal ascent's grasp slipping, and gives the
numbers docs/synthesis.md shows."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_the_synthesis_example_improves_the_active_margin_and_matches_its_page(tmp_path):
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "synthesis.py"), "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    assert done.returncode == 0, done.stderr
    r = json.loads((tmp_path / "synthesis.json").read_text())
    active, internal = r["active_ascent"], r["internal_ascent"]
    assert r["start"]["active"] < 0.0 < active["active_margin"]
    assert internal["internal_margin"] > 10 * active["internal_margin"]
    assert internal["active_margin"] < r["start"]["active"] < active["active_margin"]
    assert active["time_s"] + internal["time_s"] < 20.0
    assert (tmp_path / "synthesis.png").stat().st_size > 10_000
    page = (ROOT / "docs" / "synthesis.md").read_text()
    rows = {
        "start": (r["start"]["active"], r["start"]["internal"]),
        "climbing the active margin": (active["active_margin"], active["internal_margin"]),
        "climbing the all-internal margin": (internal["active_margin"], internal["internal_margin"]),
    }
    for label, (a, i) in rows.items():
        line = next(x for x in page.splitlines() if x.startswith(f"| {label} |"))
        shown = [float(v.replace("−", "-").strip("* ")) for v in re.findall(r"\| ([^|]+)", line)[1:3]]
        assert shown == [round(a, 2), round(i, 2)], (label, shown, a, i)
    for label, a in (("climbing the active margin", active), ("climbing the all-internal margin", internal)):
        line = next(x for x in page.splitlines() if x.startswith(f"| {label} |"))
        assert f"| {a['iterations']} | {a['solves']} |" in line, (line, a["iterations"], a["solves"])
