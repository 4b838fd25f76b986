# DMF Lab with Docker Compose (or podman-compose). From the repository root:
#
#   docker compose -f docker/compose.yaml up                   # the server and dashboard on http://127.0.0.1:8000
#   DMFLAB_DASK_SCHEDULER=tcp://scheduler:8786 \
#     docker compose -f docker/compose.yaml --profile cluster up   # + a Dask scheduler and two workers
#   DMFLAB_POSTGRES_PASSWORD=... \
#   DMFLAB_DATABASE_URL='postgresql+psycopg://dmflab:...@db:5432/dmflab' \
#     docker compose -f docker/compose.yaml --profile postgres up  # metadata in PostgreSQL 15 (service db)
#
# Every service runs the same image, so the workers have exactly the app's dmflab version and its
# pre-compiled kernels. Variables (all optional): DMFLAB_IMAGE, BASE_IMAGE (build), DMFLAB_BIND,
# DMFLAB_HOST_PORT, DMFLAB_WORKERS, DMFLAB_DASK_SCHEDULER, DMFLAB_DATABASE_URL, DMFLAB_POSTGRES_IMAGE,
# DMFLAB_POSTGRES_PASSWORD. See docker/README.md.
name: dmflab

x-image: &image
  image: ${DMFLAB_IMAGE:-dmflab:0.1.0}

x-worker: &worker
  <<: *image
  profiles: [cluster]
  depends_on:
    scheduler:
      condition: service_healthy
  environment:
    DMFLAB_DATA_DIR: /data
  # a job's progress, cancel flag and result go through its directory under /data: the workers
  # must see the app's data volume at the same path
  volumes:
    - dmflab-data:/data
  healthcheck:
    test: ["CMD", "python", "-c", "import urllib.request as u; u.urlopen('http://127.0.0.1:8789/health', timeout=4)"]
    interval: 30s
    timeout: 5s
    start_period: 20s
    retries: 3
  restart: unless-stopped
  stop_grace_period: 30s

services:
  app:
    <<: *image
    build:
      context: ..
      dockerfile: docker/Dockerfile
      args:
        BASE_IMAGE: ${BASE_IMAGE:-docker.io/library/python:3.11-slim}
    ports:
      - "${DMFLAB_BIND:-127.0.0.1}:${DMFLAB_HOST_PORT:-8000}:8000"
    environment:
      DMFLAB_DATA_DIR: /data
      DMFLAB_WORKERS: ${DMFLAB_WORKERS:-2}
      # the server listens on 0.0.0.0 inside the container and the port is published on DMFLAB_BIND:
      # published beyond loopback, it refuses to start without DMFLAB_AUTH=token (docs/security.md)
      DMFLAB_PUBLISHED_HOST: ${DMFLAB_BIND:-127.0.0.1}
      DMFLAB_AUTH: ${DMFLAB_AUTH:-none}
      DMFLAB_ALLOWED_HOSTS: ${DMFLAB_ALLOWED_HOSTS:-}
      # empty: jobs run in the app's process pool; tcp://scheduler:8786 with the cluster profile
      DMFLAB_DASK_SCHEDULER: ${DMFLAB_DASK_SCHEDULER:-}
      # empty: SQLite in /data; postgresql+psycopg://dmflab:<password>@db:5432/dmflab with the postgres
      # profile (the schema is created or upgraded by the app at start-up: Alembic, docs/api.md)
      DMFLAB_DATABASE_URL: ${DMFLAB_DATABASE_URL:-}
    depends_on:
      db:
        condition: service_healthy
        required: false      # only with the postgres profile
    volumes:
      - dmflab-data:/data
    restart: unless-stopped
    stop_grace_period: 30s

  db:
    image: ${DMFLAB_POSTGRES_IMAGE:-docker.io/library/postgres:15-bookworm}
    profiles: [postgres]
    environment:
      POSTGRES_USER: dmflab
      POSTGRES_DB: dmflab
      # the database has no published port (the compose network only); set a password of your own
      POSTGRES_PASSWORD: ${DMFLAB_POSTGRES_PASSWORD:-dmflab}
    volumes:
      - dmflab-pg:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "dmflab", "-d", "dmflab"]
      interval: 5s
      timeout: 5s
      start_period: 10s
      retries: 10
    restart: unless-stopped
    stop_grace_period: 30s

  scheduler:
    <<: *image
    profiles: [cluster]
    command: ["dask", "scheduler", "--host", "0.0.0.0", "--port", "8786", "--dashboard-address", ":8787"]
    ports:
      - "${DMFLAB_BIND:-127.0.0.1}:8787:8787"   # scheduler status page and /health
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request as u; u.urlopen('http://127.0.0.1:8787/health', timeout=4)"]
      interval: 10s
      timeout: 5s
      start_period: 10s
      retries: 5
    restart: unless-stopped

  worker-1:
    <<: *worker
    command: ["dask", "worker", "tcp://scheduler:8786", "--name", "worker-1", "--nworkers", "1",
              "--nthreads", "1", "--dashboard-address", ":8789"]

  worker-2:
    <<: *worker
    command: ["dask", "worker", "tcp://scheduler:8786", "--name", "worker-2", "--nworkers", "1",
              "--nthreads", "1", "--dashboard-address", ":8789"]

volumes:
  dmflab-data:
  dmflab-pg:
