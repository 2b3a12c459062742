# graspopt REST service. Runs exactly what `make serve` runs (`graspopt serve`),
# bound to 0.0.0.0 inside the container through the settings' environment.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# pinocchio's wheels link OpenMP (libgomp.so.1), which the slim image leaves out.
RUN apt-get update \
    && apt-get install -y --no-install-recommends libgomp1 \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /app
RUN useradd --create-home --uid 10001 graspopt

# The dependencies first, read from pyproject.toml alone (with the URDF extra), in their own
# layer: a change to the source then reinstalls only graspopt itself.
COPY pyproject.toml ./
RUN python -c "import tomllib; p = tomllib.load(open('pyproject.toml', 'rb'))['project']; \
print('\n'.join(p['dependencies'] + p['optional-dependencies']['urdf']))" > /tmp/requirements.txt \
    && pip install -r /tmp/requirements.txt \
    && python -c "import pinocchio"

COPY README.md ./
COPY solver ./solver
COPY service ./service
# --no-deps: everything it needs is in the layer above; the import checks make a broken image fail the build
RUN pip install --no-deps . \
    && python -c "import pinocchio, graspopt.solver, graspopt.service.app" \
    && rm -rf build

USER graspopt
ENV GRASPOPT_HOST=0.0.0.0 \
    GRASPOPT_PORT=8000
EXPOSE 8000

HEALTHCHECK --interval=30s --timeout=3s --start-period=15s --retries=3 \
    CMD ["python", "-c", "import os, sys, urllib.request; port = os.environ.get('GRASPOPT_PORT', '8000'); sys.exit(urllib.request.urlopen(f'http://127.0.0.1:{port}/healthz', timeout=2).status != 200)"]

CMD ["graspopt", "serve"]
