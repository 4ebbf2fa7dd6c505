"""schemathesis over the whole OpenAPI schema of a real server: no request may get a 5xx.

The server runs in its own process on the tiny world with a few recorded episodes, so the
generated requests reach real rows, real frames and the live simulation. Every operation gets
up to FUZZ_EXAMPLES generated cases (RDLNAV_FUZZ_EXAMPLES to change it).
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings

from tests.conftest import DB_KINDS, get_json, new_database, record_demos, start_server, write_world

FUZZ_EXAMPLES = int(os.environ.get("RDLNAV_FUZZ_EXAMPLES", "25"))


@pytest.fixture(scope="module", params=DB_KINDS)
def server(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    """One server on each database engine, shared by the module's tests."""
    tmp = tmp_path_factory.mktemp("fuzz")
    db, world = new_database(request, request.param, tmp), write_world(tmp)
    record_demos(db, world)
    proc, base = start_server(db=db, world=world, home=tmp)
    try:
        yield base
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def test_no_request_gets_a_server_error(server: str) -> None:
    schema = schemathesis.openapi.from_url(f"{server}/openapi.json")
    operations = [op.ok() for op in schema.get_all_operations()]
    assert len(operations) > 30, "the whole API is fuzzed"
    errors: list[str] = []
    calls = [0]

    for op in operations:

        @given(case=op.as_strategy())
        @settings(
            max_examples=FUZZ_EXAMPLES,
            deadline=None,
            suppress_health_check=list(HealthCheck),
            derandomize=True,
            database=None,
        )
        def fuzz(case) -> None:  # noqa: ANN001
            response = case.call(base_url=server, timeout=30)
            calls[0] += 1
            if response.status_code >= 500:
                errors.append(
                    f"{case.method} {case.formatted_path} {case.query or ''} {case.body!r:.200} "
                    f"-> {response.status_code}: {response.text[:300]}"
                )

        fuzz()
    assert calls[0] >= len(operations) * 5
    assert not errors, "\n".join(errors[:20])


def test_the_simulation_survived_the_fuzzing(server: str) -> None:
    health = get_json(f"{server}/api/health")
    assert health["simulation"] is True
