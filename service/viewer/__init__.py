"""The grasp viewer page (``GET /viewer``): a shipped example or a pasted spec, its 3D scene and its result.

The page is static (``index.html``, ``viewer.js``, ``viewer.css`` here) and calls the
service's own ``/v1/examples`` and ``/v1/solve``. Its one library, plotly.js, is served
from the installed ``plotly`` package, so the page works with no internet access.
"""
