"""Application settings: read once from the environment (prefix RDLNAV_), defaults run embedded."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = [
    "DEADMAN_MAX_S",
    "DEADMAN_MIN_S",
    "DEADMAN_S",
    "PROJECT_ROOT",
    "Settings",
    "get_settings",
]

# The package lives in backend/rdlnav/ of the project; worlds/, datasets/, models/ sit beside it.
PROJECT_ROOT = Path(__file__).resolve().parents[2]

# How long the driving tab may be silent (its heartbeat comes every 0.25 s) before keyboard
# driving stops, and the range `rdlnav serve --deadman-s` accepts.
DEADMAN_S = 1.0
DEADMAN_MIN_S, DEADMAN_MAX_S = 0.5, 60.0


class Settings(BaseSettings):
    """Where worlds, recordings and models live. Override with RDLNAV_<NAME> variables."""

    model_config = SettingsConfigDict(env_prefix="RDLNAV_", extra="ignore")

    worlds_dir: Path = PROJECT_ROOT / "worlds"
    datasets_dir: Path = PROJECT_ROOT / "datasets"
    models_dir: Path = PROJECT_ROOT / "models"
    # Trained models that come with the project; `rdlnav serve` copies them into models_dir.
    shipped_models_dir: Path = PROJECT_ROOT / "models" / "shipped"
    # The full reproduction that comes with the project; the evaluation page shows it as the
    # reference until this install has evaluations of its own.
    reference_dir: Path = PROJECT_ROOT / "docs" / "reproduction"
    database_url: str | None = None
    # Required to serve on anything but loopback; then every request must carry it.
    token: str | None = None
    # Host names (comma-separated) the server answers to besides loopback ones, e.g. the name
    # of the machine when serving on 0.0.0.0; "*" answers to any (a token still guards it).
    allowed_hosts: str = ""
    # A Ray cluster (host:port of its head, or "auto") for evaluation runs; unset: local processes.
    ray_address: str | None = None

    @property
    def default_db_path(self) -> Path:
        """The SQLite file used when neither --db nor RDLNAV_DATABASE_URL is given."""
        return self.datasets_dir / "rdlnav.db"

    @property
    def allowed_host_names(self) -> tuple[str, ...]:
        """RDLNAV_ALLOWED_HOSTS as a tuple of names."""
        return tuple(h.strip() for h in self.allowed_hosts.split(",") if h.strip())

    @property
    def evaluations_dir(self) -> Path:
        """Where `rdlnav eval` and evaluation jobs keep their results and figures."""
        return self.models_dir / "evaluations"

    @property
    def robot_xml(self) -> Path:
        return self.worlds_dir / "robot.xml"


@lru_cache(maxsize=1)
def get_settings() -> Settings:
    """The process-wide settings, read from the environment on first use."""
    return Settings()
