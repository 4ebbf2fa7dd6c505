# The app alone on SQLite: `RDLNAV_TOKEN=<a long secret> docker compose up --build`, then open
# http://localhost:8000/ and log in with the token. The container listens on all interfaces, so
# the app requires the token (it refuses to start without one).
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
