"""Schema migrations (Alembic): the same scripts build the declared schema on every engine."""

from __future__ import annotations

from pathlib import Path

from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import create_engine, inspect
from sqlmodel import Session, SQLModel, select

from rdlnav.data import Episode, make_engine
from rdlnav.data.db import FIRST_REVISION


def test_migrations_build_exactly_the_declared_schema(db_url: str) -> None:
    engine = make_engine(db_url)
    with engine.connect() as conn:
        ctx = MigrationContext.configure(conn, opts={"compare_type": True})
        assert compare_metadata(ctx, SQLModel.metadata) == []
        assert ctx.get_current_revision() is not None
    again = make_engine(db_url)  # idempotent: a second open changes nothing
    with again.connect() as conn:
        assert MigrationContext.configure(conn).get_current_revision() == (
            MigrationContext.configure(engine.connect()).get_current_revision()
        )


def test_a_database_from_before_migrations_is_adopted(tmp_path: Path) -> None:
    path = tmp_path / "old.db"
    old = create_engine(f"sqlite:///{path}")
    SQLModel.metadata.create_all(old)  # how databases were made before Alembic
    with Session(old) as s:
        s.add(Episode(world="train", driver="expert", control_period_s=0.4))
        s.commit()
    old.dispose()
    engine = make_engine(path)
    assert "alembic_version" in inspect(engine).get_table_names()
    with engine.connect() as conn:
        assert MigrationContext.configure(conn).get_current_revision() >= FIRST_REVISION
    with Session(engine) as s:
        assert [e.world for e in s.exec(select(Episode)).all()] == ["train"]
