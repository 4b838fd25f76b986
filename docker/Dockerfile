# DMF Lab server image: the REST API and dashboard (`dmflab serve`), also usable as a Dask
# scheduler or worker image (same dmflab version everywhere). Build from the repository root:
#
#   podman build --format docker -f docker/Dockerfile -t dmflab:0.1.0 .
#   docker build -f docker/Dockerfile -t dmflab:0.1.0 .
#
# BASE_IMAGE must provide python3 (>= 3.11) with the venv module, and useradd/groupadd. Default is
# the official Python slim image; where no registry is reachable, a Debian rootfs made with
# mmdebstrap and `podman import`ed works the same (see docker/README.md).
# No `# syntax=` line on purpose: BuildKit would try to pull the frontend image from a registry.
ARG BASE_IMAGE=docker.io/library/python:3.11-slim
FROM ${BASE_IMAGE}

# extras of pyproject.toml installed into the image (server: the API; dask: scheduler/worker/client;
# postgres: the psycopg driver — its binary wheel carries libpq, so no system package — and Alembic,
# which migrates the schema at start-up on SQLite and PostgreSQL alike)
ARG DMFLAB_EXTRAS=server,dask,postgres

ENV PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    VIRTUAL_ENV=/opt/dmflab/venv \
    PATH=/opt/dmflab/venv/bin:$PATH \
    NUMBA_CACHE_DIR=/opt/dmflab/numba-cache \
    DMFLAB_FRONTEND_DIR=/opt/dmflab/frontend \
    DMFLAB_DATA_DIR=/data \
    DMFLAB_PORT=8000

SHELL ["/bin/sh", "-eu", "-c"]

# Non-root user. Group 0 may write the kernel cache and the data directory as well, so the image
# also runs under an arbitrary UID with group 0 (`--user 12345:0`, OpenShift-style).
RUN groupadd --system --gid 10001 dmflab \
 && useradd --system --uid 10001 --gid dmflab --home-dir /home/dmflab \
        --create-home --shell /usr/sbin/nologin dmflab \
 && mkdir -p /opt/dmflab "${NUMBA_CACHE_DIR}" "${DMFLAB_DATA_DIR}" \
 && chown dmflab:0 "${NUMBA_CACHE_DIR}" "${DMFLAB_DATA_DIR}" \
 && chmod 2775 "${NUMBA_CACHE_DIR}" "${DMFLAB_DATA_DIR}"

WORKDIR /opt/dmflab

# Dependencies first, in their own layer: it is rebuilt only when pyproject.toml changes.
# Where PyPI is reached through an intercepting proxy, pass its CA bundle as the build secret
# `pip_ca` (podman/docker build --secret id=pip_ca,src=/etc/ssl/certs/ca-certificates.crt); it is
# mounted for the RUN only and never stored in a layer.
# requirements/lock.txt: the versions CI tested, as constraints (`make lock`; the hashed lock cannot be
# a constraints file: pip then wants every requirement pinned with ==)
COPY pyproject.toml docker/requirements_from_pyproject.py requirements/lock.txt /opt/dmflab/build/
RUN --mount=type=secret,id=pip_ca,required=false \
    if [ -s /run/secrets/pip_ca ]; then export PIP_CERT=/run/secrets/pip_ca; fi \
 && python3 -m venv "${VIRTUAL_ENV}" \
 && python3 /opt/dmflab/build/requirements_from_pyproject.py /opt/dmflab/build/pyproject.toml "${DMFLAB_EXTRAS}" \
        > /opt/dmflab/build/requirements.txt \
 && pip install -c /opt/dmflab/build/lock.txt -r /opt/dmflab/build/requirements.txt

# The package itself (not editable: the venv holds everything the server runs).
# setup.py copies src/frontend into the wheel (the dashboard as package data)
COPY pyproject.toml setup.py README.md /opt/dmflab/src/
COPY frontend /opt/dmflab/src/frontend
COPY backend /opt/dmflab/src/backend
COPY frontend /opt/dmflab/frontend
COPY docker/healthcheck.py /opt/dmflab/healthcheck.py
RUN --mount=type=secret,id=pip_ca,required=false \
    if [ -s /run/secrets/pip_ca ]; then export PIP_CERT=/run/secrets/pip_ca; fi \
 && pip install --no-deps /opt/dmflab/src \
 && pip check \
 && rm -rf /opt/dmflab/build /opt/dmflab/src

# Compile the numba kernels now, as the runtime user, into NUMBA_CACHE_DIR: the first request of a
# container (and every Dask worker started from this image) loads machine code instead of compiling.
# numba keys its cache on the CPU; on a different CPU model it compiles once more into the same
# (writable) directory.
USER 10001:10001
RUN python -c "import dmflab; print(f'dmflab {dmflab.__version__}: kernels compiled in {dmflab.warmup():.1f} s')" \
 && python -c "import dmflab; print(f'kernels loaded from the cache in {dmflab.warmup():.2f} s')" \
 && chmod -R g=u "${NUMBA_CACHE_DIR}"

VOLUME ["/data"]
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "/opt/dmflab/healthcheck.py"]

CMD ["sh", "-c", "exec dmflab serve --host 0.0.0.0 --port \"${DMFLAB_PORT}\""]
