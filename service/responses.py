"""JSON responses rendered by orjson: results are mostly floats, which orjson
formats several times faster than the standard library, and that is a good part
of a request's time."""

from __future__ import annotations

from typing import Any

import orjson
from starlette.responses import JSONResponse as _StarletteJSON


class JSONResponse(_StarletteJSON):
    def render(self, content: Any) -> bytes:
        return orjson.dumps(content)
