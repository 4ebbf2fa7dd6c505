# The app alone on SQLite: `RDLNAV_TOKEN=<a long secret> docker compose up --build`, then open
# http://localhost:8000/ and log in with the token. The container listens on all interfaces, so
# the app requires the token (it refuses to start without one).
# Ray nodes and the app that uses them share RAY_TOKEN (Ray's token authentication stays on).
x-ray-token: &ray-token
  - sh
  - -c
  - '[ -n "$$RAY_TOKEN" ] || { echo "set RAY_TOKEN to a long secret shared by the Ray nodes" >&2; exit 2; }; mkdir -p /run/ray && printf %s "$$RAY_TOKEN" > /run/ray/token && exec "$$@"'
  - --

services:
  app:
    build: .
    image: rdlnav:latest
    command: ["rdlnav", "serve", "--host", "0.0.0.0", "--port", "8000", "--world", "train"]
    ports:
      - "8000:8000"
    environment:
      MUJOCO_GL: egl
      RDLNAV_TOKEN: ${RDLNAV_TOKEN:?set RDLNAV_TOKEN to a long secret; every request must carry it}
      RDLNAV_DATASETS_DIR: /app/datasets
      RDLNAV_MODELS_DIR: /app/models
    volumes:
      - ./datasets:/app/datasets
      - ./models:/app/models
    healthcheck:
      test: ["CMD", "python", "-c", "import os, urllib.request as u; u.urlopen(u.Request('http://127.0.0.1:8000/api/health', headers={'Authorization': 'Bearer ' + os.environ['RDLNAV_TOKEN']}), timeout=3)"]
      interval: 10s
      timeout: 5s
      start_period: 60s
      retries: 3
    restart: unless-stopped

  # --- profile "scale": PostgreSQL, a Ray head and a Ray worker, and the app using them -------
  # RDLNAV_TOKEN=... POSTGRES_PASSWORD=... RAY_TOKEN=... docker compose --profile scale up
# (postgres refuses to start without POSTGRES_PASSWORD, the Ray nodes without RAY_TOKEN)
  # serves it on http://localhost:8001/ (the SQLite app above keeps port 8000).
  app-scale:
    profiles: ["scale"]
    image: rdlnav:latest
    build: .
    command: ["rdlnav", "serve", "--host", "0.0.0.0", "--port", "8000", "--world", "train"]
    ports:
      - "8001:8000"
    environment:
      MUJOCO_GL: egl
      RDLNAV_TOKEN: ${RDLNAV_TOKEN:?set RDLNAV_TOKEN to a long secret; every request must carry it}
      RDLNAV_DATABASE_URL: postgresql+psycopg://rdlnav:${POSTGRES_PASSWORD:-}@postgres:5432/rdlnav
      RDLNAV_RAY_ADDRESS: ray-head:6379
      RAY_AUTH_TOKEN_PATH: /run/ray/token
      RAY_TOKEN: ${RAY_TOKEN:-}
    entrypoint: *ray-token
    volumes:
      - ./models:/app/models
    depends_on:
      postgres:
        condition: service_healthy
      ray-head:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c", "import os, urllib.request as u; u.urlopen(u.Request('http://127.0.0.1:8000/api/health', headers={'Authorization': 'Bearer ' + os.environ['RDLNAV_TOKEN']}), timeout=3)"]
      interval: 10s
      timeout: 5s
      start_period: 60s
      retries: 3
    restart: unless-stopped

  postgres:
    profiles: ["scale"]
    image: postgres:15
    environment:
      POSTGRES_USER: rdlnav
      POSTGRES_DB: rdlnav
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-}
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "rdlnav", "-d", "rdlnav"]
      interval: 5s
      timeout: 5s
      retries: 10
    restart: unless-stopped

  ray-head:
    profiles: ["scale"]
    image: rdlnav:latest
    build: .
    environment:
      MUJOCO_GL: egl
      RAY_AUTH_TOKEN_PATH: /run/ray/token
      RAY_TOKEN: ${RAY_TOKEN:-}
    entrypoint: *ray-token
    command: ["ray", "start", "--head", "--port=6379", "--num-cpus=1", "--include-dashboard=false", "--disable-usage-stats", "--block"]
    volumes:
      - ./models:/app/models  # jobs on the cluster write models here
    shm_size: 1gb
    healthcheck:
      test: ["CMD", "ray", "status", "--address", "127.0.0.1:6379"]
      interval: 10s
      timeout: 10s
      start_period: 30s
      retries: 5
    restart: unless-stopped

  ray-worker:
    profiles: ["scale"]
    image: rdlnav:latest
    build: .
    environment:
      MUJOCO_GL: egl
      RAY_AUTH_TOKEN_PATH: /run/ray/token
      RAY_TOKEN: ${RAY_TOKEN:-}
    entrypoint: *ray-token
    command: ["ray", "start", "--address=ray-head:6379", "--disable-usage-stats", "--block"]
    volumes:
      - ./models:/app/models  # jobs on the cluster write models here
    shm_size: 1gb
    depends_on:
      ray-head:
        condition: service_healthy
    deploy:
      replicas: 2
    restart: unless-stopped

volumes:
  pgdata:
