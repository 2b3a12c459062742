# graspopt REST service. Runs exactly what `make serve` runs (`graspopt serve`),
# bound to 0.0.0.0 inside the container through the settings' environment.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

WORKDIR /app
RUN useradd --create-home --uid 10001 graspopt

# Dependencies and the project, from pyproject.toml alone, with the URDF form (pinocchio).
COPY pyproject.toml README.md ./
COPY solver ./solver
COPY service ./service
RUN pip install ".[urdf]"

USER graspopt
ENV GRASPOPT_HOST=0.0.0.0 \
    GRASPOPT_PORT=8000
EXPOSE 8000

HEALTHCHECK --interval=30s --timeout=3s --start-period=15s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=2).status != 200)"]

CMD ["graspopt", "serve"]
