#!/usr/bin/env bash
# Build a separate venv with the released lerobot (it brings its own torch, several GB), used
# only by `make check-lerobot`; the project's .venv is left untouched.
set -euo pipefail
VENV="${LEROBOT_VENV:-$(cd "$(dirname "$0")/../.." && pwd)/lerobot-venv}"  # beside the repository
PY="${PY:-python3.11}"
LEROBOT_SPEC="${LEROBOT_SPEC:-lerobot>=0.4,<0.5}"
avail_kb=$(df -Pk "$(dirname "$VENV")" | awk 'NR==2 {print $4}')
if [ "$avail_kb" -lt $((10 * 1024 * 1024)) ]; then
  echo "need about 10 GB free beside $VENV; $(df -h "$(dirname "$VENV")" | awk 'NR==2 {print $4}') left" >&2
  exit 1
fi
test -x "$VENV/bin/python" || "$PY" -m venv "$VENV"
"$VENV/bin/pip" install --quiet --upgrade pip
"$VENV/bin/pip" install --quiet "$LEROBOT_SPEC"
"$VENV/bin/python" -c 'import lerobot, torch; print("lerobot", lerobot.__version__, "torch", torch.__version__)'
touch "$VENV/.installed"
