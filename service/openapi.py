"""Write the OpenAPI document the app serves: ``python -m service.openapi [PATH]``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .app import app

DOCUMENT = Path(__file__).resolve().parent.parent / "openapi" / "openapi.json"


def document() -> str:
    return json.dumps(app.openapi(), indent=2, ensure_ascii=False) + "\n"


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else DOCUMENT
    path.write_text(document(), encoding="utf-8")
    print(f"wrote {path}")
