"""Database engines: SQLite in WAL mode by default, any SQLAlchemy URL when configured."""

from __future__ import annotations

import os
import socket
import sqlite3
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path

from sqlalchemy import Engine, event, inspect
from sqlmodel import Session, create_engine, select

from rdlnav.data.tables import Episode

__all__ = [
    "StorageError",
    "driver_words",
    "make_engine",
    "mark_interrupted",
    "migrate",
    "refused_write",
    "sqlite_url",
]

MIGRATIONS = Path(__file__).with_name("migrations")
FIRST_REVISION = "0001"


# How the drivers say that storage refused a write. PostgreSQL: SQLSTATE class 53 (insufficient
# resources: disk full, out of memory), 58 (system errors: I/O) and 25006 (a read-only
# transaction, as on a standby or with default_transaction_read_only). SQLite: its messages.
_PG_REFUSED = ("53", "58", "25006")
_SQLITE_REFUSED = (
    "database or disk is full",
    "attempt to write a readonly database",
    "disk i/o error",
    "unable to open database file",
)


class StorageError(RuntimeError):
    """The database refused a write: its disk is full or read-only, or the server is."""

    def __init__(self, words: str) -> None:
        super().__init__(f"the database refused a write ({words}). Is the disk full or read-only?")


def driver_words(error: BaseException) -> str:
    """The first line of what the database driver said (not the SQL SQLAlchemy appends)."""
    orig = getattr(error, "orig", None) or error
    return (str(orig).strip().splitlines() or [type(orig).__name__])[0]


def refused_write(error: BaseException) -> str | None:
    """The driver's own words if `error` (or what caused it) is a write that storage refused;
    None for any other error."""
    seen: BaseException | None = error
    while seen is not None:
        orig = getattr(seen, "orig", None) or seen
        words = driver_words(seen)
        sqlstate = getattr(orig, "sqlstate", None)
        if isinstance(sqlstate, str) and sqlstate.startswith(_PG_REFUSED):
            return words
        if isinstance(orig, sqlite3.OperationalError) and words.lower().startswith(_SQLITE_REFUSED):
            return words
        seen = seen.__cause__
    return None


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
    if url.startswith("sqlite"):
        engine = create_engine(url, connect_args={"check_same_thread": False})
        event.listen(engine, "connect", _sqlite_pragmas)
    else:  # a server: a pooled connection it dropped (restart, failover) is replaced unseen
        engine = create_engine(url, pool_pre_ping=True)
    migrate(engine)
    return engine


def _alembic_config():  # noqa: ANN202 (alembic.config.Config)
    from alembic.config import Config

    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    return cfg


def migrate(engine: Engine) -> None:
    """Bring the schema to the newest migration (Alembic, the same scripts for every engine).

    A database made before migrations existed (tables but no alembic_version) is stamped with
    the first revision, whose schema it has, and upgraded from there.
    """
    from alembic import command
    from alembic.runtime.migration import MigrationContext
    from alembic.script import ScriptDirectory

    cfg = _alembic_config()
    head = ScriptDirectory.from_config(cfg).get_current_head()
    with engine.begin() as conn:
        if MigrationContext.configure(conn).get_current_revision() == head:
            return  # the common case: nothing to do, and no script is run
        cfg.attributes["connection"] = conn
        tables = set(inspect(conn).get_table_names())
        if "episode" in tables and "alembic_version" not in tables:
            command.stamp(cfg, FIRST_REVISION)
        command.upgrade(cfg, "head")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def mark_interrupted(engine: Engine, ids: Iterable[int] | None = None) -> list[int]:
    """Mark episodes left `recording` as interrupted; returns their ids.

    Without `ids`: those whose writing process is gone. With `ids`: those episodes, whoever
    wrote them (a live recorder whose closing write was refused).
    """
    host = socket.gethostname()
    query = select(Episode).where(Episode.status == "recording")
    if ids is not None:
        query = query.where(Episode.id.in_(list(ids)))  # type: ignore[union-attr]
    done = []
    with Session(engine) as session:
        for ep in session.exec(query).all():
            alive = ep.writer_host == host and ep.writer_pid is not None and _alive(ep.writer_pid)
            if ids is None and alive:
                continue
            ep.status = "interrupted"
            ep.ended_at = ep.ended_at or datetime.now(UTC)
            session.add(ep)
            done.append(ep.id)
        session.commit()
    return done
