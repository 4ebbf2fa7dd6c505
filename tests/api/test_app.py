"""The app's wiring: every router is included, and the API is the documented one."""

from __future__ import annotations

from pathlib import Path

from rdlnav.api import AppCfg, create_app

API = {
    ("post", "/api/control"),
    ("post", "/api/drive"),
    ("get", "/api/episodes"),
    ("post", "/api/episodes/bulk"),
    ("get", "/api/episodes/table"),
    ("get", "/api/episodes/{episode_id}/edits"),
    ("post", "/api/episodes/{episode_id}/edits"),
    ("get", "/api/episodes/{episode_id}/expert"),
    ("get", "/api/episodes/{episode_id}/frames/{index}/{image}"),
    ("get", "/api/episodes/{episode_id}/grid/{index}"),
    ("post", "/api/episodes/{episode_id}/redo"),
    ("post", "/api/episodes/{episode_id}/replay"),
    ("get", "/api/episodes/{episode_id}/tracks"),
    ("post", "/api/episodes/{episode_id}/undo"),
    ("get", "/api/evaluations"),
    ("get", "/api/evaluations/table"),
    ("get", "/api/evaluations/reference"),
    ("get", "/api/evaluations/reference/figures/{name}.png"),
    ("get", "/api/evaluations/{eval_id}"),
    ("get", "/api/evaluations/{eval_id}/figure.png"),
    ("post", "/api/export"),
    ("get", "/api/health"),
    ("get", "/api/jobs"),
    ("post", "/api/jobs"),
    ("get", "/api/jobs/{job_id}"),
    ("post", "/api/jobs/{job_id}/cancel"),
    ("get", "/api/jobs/{job_id}/events"),
    ("get", "/api/kinds"),
    ("get", "/api/metrics"),
    ("get", "/api/models"),
    ("get", "/api/models/{model_id}"),
    ("post", "/api/recording/start"),
    ("post", "/api/recording/stop"),
    ("get", "/api/state"),
    ("get", "/api/training/defaults"),
    ("get", "/api/training/check"),
    ("get", "/api/collect/defaults"),
    ("get", "/api/dagger/defaults"),
    ("get", "/api/drive/showcase"),
    ("post", "/api/world"),
    ("get", "/api/worlds"),
    ("get", "/api/worlds/choices"),
    ("get", "/api/worlds/{name}/geometry"),
}


def test_openapi_lists_the_whole_api(tmp_path: Path) -> None:
    app = create_app(AppCfg(world="tiny", db=tmp_path / "unused.db"))  # nothing starts
    paths = app.openapi()["paths"]
    assert {(m, p) for p, ops in paths.items() for m in ops} == API
    assert paths["/api/episodes/{episode_id}/edits"]["post"]["responses"].keys() >= {"201"}
    assert not (tmp_path / "unused.db").exists(), "building the app opens no database"
