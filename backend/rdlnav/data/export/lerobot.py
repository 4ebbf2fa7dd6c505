"""A LeRobot dataset, format v3.0 (what `LeRobotDataset(repo_id, root=DIR)` of lerobot 0.4
reads), written with pyarrow alone.

    meta/info.json       codebase_version "v3.0", fps (1 / control period), features, totals,
                         data_path, chunk and file sizes
    meta/tasks.parquet   task_index, with the task text as the (pandas) index
    meta/stats.json      per feature: min, max, mean, std, count, q01, q10, q50, q90, q99
    meta/episodes/chunk-000/file-000.parquet
        episode_index, tasks, length, data/chunk_index, data/file_index, dataset_from_index,
        dataset_to_index, meta/episodes/chunk_index, meta/episodes/file_index,
        stats/<feature>/<stat>, and source_episode_id, world, driver, split, tags
    data/chunk-000/file-000.parquet   (file-001... after about 100 MB; an episode is one file)
        action                    the effective command, degrees
        observation.state         x, y (m), yaw_deg, roll_deg, pitch_deg
        observation.depth_grid    the 96 depth-grid values; observation.expert: the 4 features
        observation.images.rgb    image: the recorded JPEG (or PNG) bytes, (H, W, 3)
        observation.depth         image: the recorded 16-bit PNG, millimetres, 0 = no return
        next.done                 the episode's last kept frame
        source_frame_index        the frame's index in the recorded episode
        timestamp, frame_index, episode_index, index, task_index

LeRobot returns `observation.images.rgb` as float32 (3, H, W) in [0, 1] and `observation.depth`
as int16 (1, H, W) (PIL reads the PNG as I;16): `depth.to(torch.int32) & 0xFFFF` gives the
millimetres exactly. Its statistics are in millimetres, shaped (1, 1, 1). Excluded frames are
dropped, so frame_index and timestamp count kept frames; source_frame_index keeps the gaps.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from rdlnav.data.export import stats as st
from rdlnav.data.export.frames import (
    EXPERT_NAMES,
    GRID_NAMES,
    STATE_NAMES,
    ExportEpisode,
    ExportError,
    depth_mm,
    rgb,
    state,
    vector,
)

__all__ = ["CODEBASE_VERSION", "write_lerobot"]

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
DATA_FILE_MB = 100
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-000/file-000.parquet"
IMAGE_AXES = ["height", "width", "channels"]
INDEX_FEATURES = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": {"dtype": "int64", "shape": [1], "names": None},
    "episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "index": {"dtype": "int64", "shape": [1], "names": None},
    "task_index": {"dtype": "int64", "shape": [1], "names": None},
}
Features = dict[str, dict]


def _names(names: tuple[str, ...], n: int) -> list[str] | None:
    return list(names) if len(names) == n else None


def _features(e: ExportEpisode) -> Features:
    f = e.frames[0]
    n_grid, n_expert = len(vector(f.grid)), len(vector(f.expert))
    image = {"dtype": "image", "shape": list(rgb(f).shape), "names": IMAGE_AXES}
    depth = {"dtype": "image", "shape": [*depth_mm(f).shape, 1], "names": IMAGE_AXES}
    return {
        "action": {"dtype": "float32", "shape": [1], "names": ["heading_change_deg"]},
        "observation.state": {"dtype": "float32", "shape": [5], "names": list(STATE_NAMES)},
        "observation.depth_grid": {
            "dtype": "float32",
            "shape": [n_grid],
            "names": _names(GRID_NAMES, n_grid),
        },
        "observation.expert": {
            "dtype": "float32",
            "shape": [n_expert],
            "names": _names(EXPERT_NAMES, n_expert),
        },
        "observation.images.rgb": image,
        "observation.depth": {**depth, "info": {"unit": "mm", "png": "uint16, 0 = no return"}},
        "next.done": {"dtype": "bool", "shape": [1], "names": None},
        "source_frame_index": {"dtype": "int64", "shape": [1], "names": None},
        **INDEX_FEATURES,
    }


_SCALARS = {"float32": pa.float32(), "int64": pa.int64(), "bool": pa.bool_()}
_IMAGE = pa.struct([("bytes", pa.binary()), ("path", pa.string())])


def _arrow_type(ft: dict) -> pa.DataType:
    if ft["dtype"] == "image":
        return _IMAGE
    scalar = _SCALARS[ft["dtype"]]
    return scalar if ft["shape"] == [1] else pa.list_(scalar, ft["shape"][0])


def _hf_feature(ft: dict) -> dict:
    """The feature as the `datasets` library writes it into a parquet file's metadata."""
    if ft["dtype"] == "image":
        return {"_type": "Image"}
    value = {"dtype": ft["dtype"], "_type": "Value"}
    return (
        value
        if ft["shape"] == [1]
        else {"feature": value, "length": ft["shape"][0], "_type": "List"}
    )


def _schema(features: Features) -> pa.Schema:
    hf = {"info": {"features": {k: _hf_feature(ft) for k, ft in features.items()}}}
    fields = [pa.field(k, _arrow_type(ft)) for k, ft in features.items()]
    return pa.schema(fields, metadata={"huggingface": json.dumps(hf)})


def _task(e: ExportEpisode) -> str:
    return f"follow the wall along the route of world {e.episode.world}"


def _columns(e: ExportEpisode, *, n: int, start: int, task: int, fps: float) -> dict[str, list]:
    """The data table's columns for one episode."""
    count, ext = len(e.frames), "jpg" if e.episode.color_format == "jpeg" else "png"
    return {
        "action": e.actions.tolist(),
        "observation.state": [state(f) for f in e.frames],
        "observation.depth_grid": [vector(f.grid).tolist() for f in e.frames],
        "observation.expert": [vector(f.expert).tolist() for f in e.frames],
        "observation.images.rgb": [
            {"bytes": f.color, "path": f"frame-{i:06d}.{ext}"} for i, f in enumerate(e.frames)
        ],
        "observation.depth": [
            {"bytes": f.depth_png, "path": f"frame-{i:06d}.png"} for i, f in enumerate(e.frames)
        ],
        "next.done": [i == count - 1 for i in range(count)],
        "source_frame_index": [f.index for f in e.frames],
        "timestamp": [i / fps for i in range(count)],
        "frame_index": list(range(count)),
        "episode_index": [n] * count,
        "index": list(range(start, start + count)),
        "task_index": [task] * count,
    }


def _image_stats(e: ExportEpisode, features: Features) -> dict[str, st.Stats]:
    """Statistics of the two images, checking that their shapes match the dataset's."""
    frames = [e.frames[i] for i in st.sample_indices(len(e.frames))]
    images = np.stack([st.downsample(rgb(f)) for f in frames])
    depths = np.stack([st.downsample(depth_mm(f))[..., None] for f in frames])
    first = e.frames[0]
    for key, shape in (
        ("observation.images.rgb", rgb(first).shape),
        ("observation.depth", (*depth_mm(first).shape, 1)),
    ):
        if list(shape) != features[key]["shape"]:
            raise ExportError(
                f"episode {e.episode.id}: {key} is {list(shape)}, the dataset's is "
                f"{features[key]['shape']}; export episodes of one camera size together"
            )
    return {
        "observation.images.rgb": st.image_stats(images, scale=255.0),
        "observation.depth": st.image_stats(depths, scale=1.0),
    }


def _episode_stats(table: pa.Table, e: ExportEpisode, features: Features) -> dict[str, st.Stats]:
    out = {}
    for key, ft in features.items():
        if ft["dtype"] != "image":
            column = table.column(key).combine_chunks()
            values = column.flatten() if pa.types.is_fixed_size_list(column.type) else column
            out[key] = st.vector_stats(
                values.to_numpy(zero_copy_only=False).reshape(len(table), -1)
            )
    return {**out, **_image_stats(e, features)}


@dataclass(kw_only=True)
class _DataFiles:
    """The data parquet files: episodes go into the current file until it reaches the limit."""

    out: Path
    schema: pa.Schema
    limit_bytes: int
    chunk: int = 0
    file: int = 0
    size: int = 0
    writer: pq.ParquetWriter | None = None

    def write(self, table: pa.Table) -> tuple[int, int]:
        """Write one episode's table; returns the (chunk, file) it went into."""
        if self.writer is not None and self.size + table.nbytes > self.limit_bytes:
            self.close()
            self.chunk, self.file = divmod(self.chunk * CHUNKS_SIZE + self.file + 1, CHUNKS_SIZE)
        if self.writer is None:
            path = self.out / DATA_PATH.format(chunk_index=self.chunk, file_index=self.file)
            path.parent.mkdir(parents=True, exist_ok=True)
            self.writer, self.size = pq.ParquetWriter(path, self.schema), 0
        self.writer.write_table(table)
        self.size += table.nbytes
        return self.chunk, self.file

    def close(self) -> None:
        """Finish the current file."""
        if self.writer is not None:
            self.writer.close()
            self.writer = None


def _flat_stats(stats: dict[str, st.Stats]) -> dict[str, list]:
    return {f"stats/{k}/{s}": v.tolist() for k, ft in stats.items() for s, v in ft.items()}


def _episode_row(
    e: ExportEpisode,
    *,
    n: int,
    start: int,
    where: tuple[int, int],
    task: str,
    stats: dict[str, st.Stats],
) -> dict:
    """One row of meta/episodes: where the episode's frames are, its stats, its source."""
    ep = e.episode
    return {
        "episode_index": n,
        "tasks": [task],
        "length": len(e.frames),
        "data/chunk_index": where[0],
        "data/file_index": where[1],
        "dataset_from_index": start,
        "dataset_to_index": start + len(e.frames),
        **_flat_stats(stats),
        "meta/episodes/chunk_index": 0,
        "meta/episodes/file_index": 0,
        "source_episode_id": ep.id,
        "world": ep.world,
        "driver": ep.driver,
        "split": ep.split,
        "tags": list(ep.tags),
    }


_OWN_TYPES = {"split": pa.string(), "tags": pa.list_(pa.string()), "world": pa.string()}


def _write_episodes(rows: list[dict], out: Path) -> None:
    columns = {k: [r[k] for r in rows] for k in rows[0]}
    table = pa.table({k: pa.array(v, _OWN_TYPES.get(k)) for k, v in columns.items()})
    path = out / EPISODES_PATH
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, path)


def _write_tasks(tasks: list[str], out: Path) -> None:
    """meta/tasks.parquet as pandas writes a frame indexed by task (LeRobot reads it so)."""
    index = "__index_level_0__"
    pandas_meta = {
        "index_columns": [index],
        "column_indexes": [
            {
                "name": None,
                "field_name": None,
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": {"encoding": "UTF-8"},
            }
        ],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": None,
                "field_name": index,
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
    }
    table = pa.table(
        {"task_index": pa.array(range(len(tasks)), pa.int64()), index: pa.array(tasks, pa.string())}
    )
    pq.write_table(
        table.replace_schema_metadata({"pandas": json.dumps(pandas_meta)}),
        out / "meta" / "tasks.parquet",
    )


@dataclass(kw_only=True)
class _Meta:
    """The dataset's settings, and what its metadata gathers while the episodes are written."""

    fps: float
    file_mb: int
    rows: list[dict] = field(default_factory=list)
    stats: list[dict[str, st.Stats]] = field(default_factory=list)
    tasks: list[str] = field(default_factory=list)
    frames: int = 0


def _info(meta: _Meta, features: Features) -> dict:
    return {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": "pioneer3at-sim",
        "total_episodes": len(meta.rows),
        "total_frames": meta.frames,
        "total_tasks": len(meta.tasks),
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": meta.file_mb,
        "video_files_size_in_mb": 200,
        "fps": int(meta.fps) if float(meta.fps).is_integer() else meta.fps,
        "splits": {"train": f"0:{len(meta.rows)}"},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": features,
    }


def _write_meta(meta: _Meta, features: Features, out: Path) -> None:
    _write_episodes(meta.rows, out)
    _write_tasks(meta.tasks, out)
    total = {
        k: {s: v.tolist() for s, v in ft.items()} for k, ft in st.aggregate(meta.stats).items()
    }
    (out / "meta" / "stats.json").write_text(json.dumps(total, indent=4))
    (out / "meta" / "info.json").write_text(json.dumps(_info(meta, features), indent=4))


def write_lerobot(
    exported: Iterable[ExportEpisode], out: Path, *, fps: float, file_mb: int = DATA_FILE_MB
) -> tuple[int, int]:
    """Write the episodes as a LeRobot v3.0 dataset under `out`; returns (episodes, frames).

    A data file takes episodes until it holds about `file_mb` MB; then the next one starts.
    """
    meta, features, files = _Meta(fps=fps, file_mb=file_mb), None, None
    try:
        for n, e in enumerate(exported):
            if features is None:
                features = _features(e)
                files = _DataFiles(out=out, schema=_schema(features), limit_bytes=file_mb << 20)
            task = _task(e)
            if task not in meta.tasks:
                meta.tasks.append(task)
            cols = _columns(e, n=n, start=meta.frames, task=meta.tasks.index(task), fps=fps)
            table = pa.table(cols, schema=files.schema)
            stats = _episode_stats(table, e, features)
            where = files.write(table)
            meta.rows.append(
                _episode_row(e, n=n, start=meta.frames, where=where, task=task, stats=stats)
            )
            meta.stats.append(stats)
            meta.frames += len(e.frames)
    finally:
        if files is not None:
            files.close()
    if features is None:
        raise ExportError("nothing to export: every frame of the selected episodes is excluded")
    _write_meta(meta, features, out)
    return len(meta.rows), meta.frames
