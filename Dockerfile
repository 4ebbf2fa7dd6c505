# rdlnav: the web app with headless MuJoCo rendering (EGL + Mesa on the CPU).
FROM python:3.11-slim-bookworm

RUN apt-get update \
 && apt-get install -y --no-install-recommends libegl1 libgl1-mesa-dri libgles2 libglib2.0-0 \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /app
ENV MUJOCO_GL=egl PYTHONUNBUFFERED=1 \
    RDLNAV_DATASETS_DIR=/app/datasets RDLNAV_MODELS_DIR=/app/models
COPY pyproject.toml README.md ./
COPY backend ./backend
COPY frontend ./frontend
COPY worlds ./worlds
# The shipped reproduction, which the evaluation page shows as its reference.
COPY docs/reproduction ./docs/reproduction
# The CPU build of torch: a plain `pip install torch` pulls a multi-GB CUDA build.
RUN pip install --no-cache-dir torch==2.13.0 --extra-index-url https://download.pytorch.org/whl/cpu \
 && pip install --no-cache-dir -e '.[scale]'

EXPOSE 8000
CMD ["rdlnav", "serve", "--host", "0.0.0.0", "--port", "8000"]
