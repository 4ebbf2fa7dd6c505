"""schemathesis over the whole OpenAPI schema of a real server: no request may get a 5xx.

The server runs in its own process on the tiny world with a few recorded episodes, so the
generated requests reach real rows, real frames and the live simulation. Every operation gets
up to FUZZ_EXAMPLES generated cases that fit the schema (RDLNAV_FUZZ_EXAMPLES to change it)
and two thirds as many that do not. schemathesis writes JSON without NaN or Infinity and keeps
integers within the schema's bounds, so a second test sends every parameter and every body
field each hostile value (HOSTILE_*): what Python's JSON parser takes but JSON has no word
for, integers beyond every database column, names longer than a file name may be, and NUL.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from typing import Any
from urllib.parse import quote

import pytest
import requests
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis import GenerationMode

from tests.conftest import DB_KINDS, get_json, new_database, record_demos, serving, write_world

FUZZ_EXAMPLES = int(os.environ.get("RDLNAV_FUZZ_EXAMPLES", "15"))
# What a parameter or a JSON field may be sent besides what the schema allows.
HOSTILE_NUMBERS: list[Any] = [math.nan, math.inf, -math.inf, 1e308, 2**31, 2**63, -(2**63) - 1]
HOSTILE_TEXT = ["a" * 5000, "\U0001d538" * 100, "..", "\x00"]  # 𝔸: 4 bytes in UTF-8
HOSTILE_WORDS = ["NaN", "Infinity", "-Infinity", "1e400", "9" * 30, *HOSTILE_TEXT]


@pytest.fixture(scope="module", params=DB_KINDS)
def server(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    """One server on each database engine, shared by the module's tests."""
    tmp = tmp_path_factory.mktemp("fuzz")
    db, world = new_database(request, request.param, tmp), write_world(tmp)
    record_demos(db, world)
    with serving(db=db, world=world, home=tmp) as base:
        yield base


def test_no_request_gets_a_server_error(server: str) -> None:
    schema = schemathesis.openapi.from_url(f"{server}/openapi.json")
    spec = get_json(f"{server}/openapi.json")
    operations = [op.ok() for op in schema.get_all_operations()]
    assert len(operations) > 30, "the whole API is fuzzed"
    errors: list[str] = []
    calls = [0]
    for op in operations:
        raw = spec["paths"][op.path][op.method.lower()]
        n = _SLOW.get(op.label, FUZZ_EXAMPLES)
        _fuzz(op, GenerationMode.POSITIVE, n, server, errors, calls)
        if _can_be_wrong(raw):
            _fuzz(op, GenerationMode.NEGATIVE, max(n * 2 // 3, 1), server, errors, calls)
        _cancel_jobs(server)
    assert calls[0] >= len(operations) * 5
    assert not errors, "\n".join(errors[:20])


# Operations whose every valid request does real work: an export writes a whole data set.
_SLOW = {"POST /api/export": 3}


def _cancel_jobs(server: str) -> None:
    """Cancel the jobs that valid requests queued, so their workers stop taking the cores."""
    for job in get_json(f"{server}/api/jobs?limit=500"):
        if job["status"] in ("queued", "running"):
            requests.post(f"{server}/api/jobs/{job['id']}/cancel", json={}, timeout=30)


def _can_be_wrong(op: dict[str, Any]) -> bool:
    """Whether some request to `op` breaks its schema: not so for one that takes nothing but
    free text in its path."""
    if op.get("requestBody"):
        return True
    return any(
        p["schema"].get("type") != "string" or set(p["schema"]) - {"type", "title"}
        for p in op.get("parameters", [])
    )


def _fuzz(
    op: Any, mode: GenerationMode, n: int, server: str, errors: list[str], calls: list[int]
) -> None:
    """Send up to `n` cases of `op` in `mode`; note each that got a 5xx."""

    @given(case=op.as_strategy(mode))
    @settings(
        max_examples=n,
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


def test_nan_infinity_huge_numbers_and_long_names_get_no_server_error(server: str) -> None:
    spec = get_json(f"{server}/openapi.json")
    errors: list[str] = []
    sent: dict[str, int] = {}
    for path, ops in spec["paths"].items():
        for method, op in ops.items():
            name = f"{method.upper()} {path}"
            for url, params, body in _hostile_requests(spec, path, op):
                r = requests.request(
                    method,
                    server + url,
                    params=params,
                    data=None if body is None else json.dumps(body),
                    headers={"Content-Type": "application/json"},
                    timeout=30,
                )
                sent[name] = sent.get(name, 0) + 1
                if r.status_code >= 500:
                    what = f"{url[:100]} {params!r:.100} {json.dumps(body)[:200]}"
                    errors.append(f"{method.upper()} {what} -> {r.status_code}: {r.text[:300]}")
    with_inputs = [
        f"{m.upper()} {p}"
        for p, ops in spec["paths"].items()
        for m, op in ops.items()
        if op.get("parameters") or op.get("requestBody")
    ]
    assert sorted(sent) == sorted(with_inputs), "every operation that takes input is sent some"
    assert not errors, "\n".join(errors[:20])


def test_the_simulation_survived_the_fuzzing(server: str) -> None:
    health = get_json(f"{server}/api/health")
    assert health["simulation"] is True


def _hostile_requests(
    spec: dict[str, Any], path: str, op: dict[str, Any]
) -> Iterator[tuple[str, dict[str, str], Any]]:
    """(URL, query, JSON body) of requests that are plain but for one hostile value each."""
    params = op.get("parameters", [])
    base_path = {p["name"]: _plain(spec, p["schema"]) for p in params if p["in"] == "path"}
    schema = op.get("requestBody", {}).get("content", {}).get("application/json", {})
    bodies = _bodies(spec, schema["schema"]) if schema else [None]

    def url(**values: Any) -> str:
        return path.format(**{k: quote(str(v), safe="") for k, v in (base_path | values).items()})

    for p in params:
        for word in HOSTILE_WORDS:
            if p["in"] == "path":
                yield url(**{p["name"]: word}), {}, bodies[0]
            elif p["in"] == "query":
                yield url(), {p["name"]: word}, bodies[0]
    if not schema:
        return
    for value in HOSTILE_NUMBERS:
        yield url(), {}, value
    for body in bodies:
        for key in body:
            for value in [*HOSTILE_NUMBERS, *HOSTILE_TEXT]:
                yield url(), {}, body | {key: value}
                yield url(), {}, body | {key: [value]}


def _bodies(spec: dict[str, Any], schema: dict[str, Any]) -> list[dict[str, Any]]:
    """A plain body of each object schema that `schema` allows, every field in it set."""
    schema = _resolve(spec, schema)
    options = schema.get("oneOf") or schema.get("anyOf") or [schema]
    out = []
    for option in map(lambda s: _resolve(spec, s), options):
        if option.get("type") == "object":
            props = option.get("properties", {})
            out.append({k: _plain(spec, v) for k, v in props.items()})
    return out


def _plain(spec: dict[str, Any], schema: dict[str, Any]) -> Any:
    """The plainest value `schema` allows (null where it allows null)."""
    schema = _resolve(spec, schema)
    if "const" in schema:
        return schema["const"]
    if "enum" in schema:
        return schema["enum"][0]
    if "anyOf" in schema:
        return _plain(spec, schema["anyOf"][-1])
    kind = schema.get("type")
    if kind == "integer":
        return max(int(schema.get("minimum", 1)), 1)
    if kind == "number":
        return 0.0
    if kind == "boolean":
        return False
    if kind == "string":
        return "x" * max(schema.get("minLength", 1), 1)
    if kind == "array":
        return [_plain(spec, schema["items"])] * schema.get("minItems", 0)
    return None


def _resolve(spec: dict[str, Any], schema: dict[str, Any]) -> dict[str, Any]:
    ref = schema.get("$ref")
    return spec["components"]["schemas"][ref.rsplit("/", 1)[1]] if ref else schema
