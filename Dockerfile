# graspopt REST service. Runs exactly what `make serve` runs (`graspopt serve`),
# bound to 0.0.0.0 inside the container through the settings' environment.

# Stage 1 builds graspopt's wheel: its kernels (solver/kernels/*.pyx) are compiled C, and the slim
# image has no compiler. pip fetches the build requirements (setuptools, Cython, scipy) itself.
FROM python:3.11-slim AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
# the official image carries Python's headers; an image of Debian's own Python needs Debian's
RUN apt-get update \
    && apt-get install -y --no-install-recommends gcc libc6-dev \
    && (python -c "import os, sys, sysconfig; sys.exit(not os.path.exists(sysconfig.get_paths()['include'] + '/Python.h'))" \
        || apt-get install -y --no-install-recommends python3.11-dev) \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY pyproject.toml README.md ./
COPY delivery ./delivery
COPY solver ./solver
COPY service ./service
RUN pip wheel --no-deps --wheel-dir /wheels .

# Stage 2: the service, without the compiler.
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

# The dependencies first, read from pyproject.toml alone (the core, and the service, plots and URDF
# extras, whose references to graspopt's own extras are dropped), in their own layer: a change to
# the source then reinstalls only graspopt itself.
COPY pyproject.toml ./
RUN python -c "import tomllib; p = tomllib.load(open('pyproject.toml', 'rb'))['project']; \
extra = p['optional-dependencies']; wanted = [r for e in ('service', 'plots', 'urdf') for r in extra[e]]; \
print('\n'.join(p['dependencies'] + [r for r in wanted if not r.startswith('graspopt')]))" > /tmp/requirements.txt \
    && pip install -r /tmp/requirements.txt \
    && python -c "import pinocchio"

# --no-deps: everything it needs is in the layer above; the import checks make a broken image fail the
# build (the kernel's import among them: it links scipy's LAPACK when loaded)
COPY --from=build /wheels /wheels
RUN pip install --no-deps /wheels/*.whl \
    && python -c "import pinocchio, graspopt.solver, graspopt.cli, graspopt.service.app, graspopt.solver.kernels.bases" \
    && rm -rf /wheels

USER graspopt
ENV GRASPOPT_HOST=0.0.0.0 \
    GRASPOPT_PORT=8000
EXPOSE 8000

HEALTHCHECK --interval=30s --timeout=3s --start-period=15s --retries=3 \
    CMD ["python", "-c", "import os, sys, urllib.request; port = os.environ.get('GRASPOPT_PORT', '8000'); sys.exit(urllib.request.urlopen(f'http://127.0.0.1:{port}/healthz', timeout=2).status != 200)"]

CMD ["graspopt", "serve"]
