"""Database engines: SQLite in WAL mode by default, any SQLAlchemy URL when configured."""

from __future__ import annotations

import os
import socket
from datetime import UTC, datetime
from pathlib import Path

from sqlalchemy import Engine, event
from sqlmodel import Session, SQLModel, create_engine, select

from rdlnav.data.tables import Episode

__all__ = ["make_engine", "mark_interrupted", "sqlite_url"]


def sqlite_url(path: Path) -> str:
    return f"sqlite:///{path}"


def _sqlite_pragmas(dbapi_conn, _record) -> None:  # noqa: ANN001 (DB-API connection)
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA journal_mode=WAL")
    # NORMAL in WAL mode loses nothing on a process crash; only a power cut can cost the last
    # transactions, never integrity.
    cur.execute("PRAGMA synchronous=NORMAL")
    cur.execute("PRAGMA foreign_keys=ON")
    cur.execute("PRAGMA busy_timeout=10000")
    cur.close()


def make_engine(url_or_path: str | Path) -> Engine:
    """An engine with the schema created; a plain path means a SQLite file."""
    url = str(url_or_path)
    if "://" not in url:
        path = Path(url)
        path.parent.mkdir(parents=True, exist_ok=True)
        url = sqlite_url(path)
    engine = create_engine(
        url, connect_args={"check_same_thread": False} if url.startswith("sqlite") else {}
    )
    if url.startswith("sqlite"):
        event.listen(engine, "connect", _sqlite_pragmas)
    SQLModel.metadata.create_all(engine)
    return engine


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def mark_interrupted(engine: Engine) -> list[int]:
    """Mark episodes left `recording` by a process that is gone as interrupted; returns ids."""
    host = socket.gethostname()
    done = []
    with Session(engine) as session:
        for ep in session.exec(select(Episode).where(Episode.status == "recording")).all():
            if ep.writer_host == host and ep.writer_pid is not None and _alive(ep.writer_pid):
                continue
            ep.status = "interrupted"
            ep.ended_at = ep.ended_at or datetime.now(UTC)
            session.add(ep)
            done.append(ep.id)
        session.commit()
    return done
