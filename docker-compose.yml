# The app alone on SQLite: `docker compose up --build`, then open http://localhost:8000/
services:
  app:
    build: .
    image: rdlnav:latest
    command: ["rdlnav", "serve", "--host", "0.0.0.0", "--port", "8000", "--world", "train"]
    ports:
      - "8000:8000"
    environment:
      MUJOCO_GL: egl
      RDLNAV_DATASETS_DIR: /app/datasets
      RDLNAV_MODELS_DIR: /app/models
    volumes:
      - ./datasets:/app/datasets
      - ./models:/app/models
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=3)"]
      interval: 10s
      timeout: 5s
      start_period: 60s
      retries: 3
    restart: unless-stopped
