"""LeRobot v3.0 datasets of SwRL episodes: create, append (resume), write whole episodes, read back.

Writing goes through lerobot's own API (`LeRobotDataset.create` / `add_frame` / `save_episode` /
`finalize`). An episode is written only once it is complete, so a dataset on disk never holds a
partial episode. Reading for tools (info, validate, HDF5, replay) goes straight to the parquet files
with pyarrow: it needs no Hub, is fast, and reports a damaged file by name.

Besides lerobot's own metadata, every dataset carries `meta/swrl_rlpd.json` (env id, env version,
object, case keys, how it was collected, the seeds used) so a dataset can be traced to its source.
"""

from __future__ import annotations

import contextlib
import json
import os
import warnings
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from swrl_rlpd.envs.objects import get_object

FPS = 100
ROBOT_TYPE = "fr3"
COLLECTION_META = Path("meta") / "swrl_rlpd.json"
# Columns lerobot adds to every frame (not part of swrl_rlpd's schema).
LEROBOT_COLUMNS = ("timestamp", "frame_index", "episode_index", "index", "task_index")

def task_for(object_name: str) -> str:
    """The dataset's natural-language task (lerobot's `task`), from the object's declaration."""
    return get_object(object_name).task


def repo_id_for(root: str | Path) -> str:
    """A local repo id (`local/<folder>`): lerobot needs one even for datasets that never leave disk."""
    return f"local/{Path(root).resolve().name}"


def _offline() -> None:
    # A local dataset must never reach for the Hub: with HF_HUB_OFFLINE a missing file fails at once.
    os.environ.setdefault("HF_HUB_OFFLINE", "1")


def quiet() -> None:
    """Silence what lerobot prints per episode (a `datasets` Map bar, a bool-histogram warning),
    which would drown the collection progress bar."""
    import datasets

    datasets.disable_progress_bars()
    warnings.filterwarnings("ignore", message="Converting input from bool", category=RuntimeWarning)


def portable_path(path: str | Path) -> str:
    """A path as dataset metadata stores it: relative paths as given, absolute ones by their folder
    name alone, so that no local directory layout (user names, home folders) goes into published
    metadata."""
    path = Path(path)
    return path.name if path.is_absolute() else str(path)


def is_nonempty_dir(path: str | Path) -> bool:
    path = Path(path)
    return path.is_dir() and any(path.iterdir())


def create_dataset(root: str | Path, features: dict[str, dict], repo_id: str | None = None):
    """A new, empty LeRobotDataset at `root` (which must not exist or be empty)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    quiet()
    root = Path(root)
    if is_nonempty_dir(root):
        raise FileExistsError(f"{root} exists and is not empty; choose a new folder or resume it")
    if root.is_dir():
        root.rmdir()  # lerobot's create refuses an existing folder, even an empty one
    return LeRobotDataset.create(
        repo_id=repo_id or repo_id_for(root),
        fps=FPS,
        features=features,
        root=root,
        robot_type=ROBOT_TYPE,
        use_videos=False,
    )


def open_dataset(root: str | Path, repo_id: str | None = None):
    """Open an existing local dataset with stock lerobot (offline); appending to it resumes it."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    _offline()
    quiet()
    root = Path(root)
    if not (root / "meta" / "info.json").is_file():
        raise FileNotFoundError(f"{root} is not a LeRobot dataset (no meta/info.json)")
    return LeRobotDataset(repo_id or repo_id_for(root), root=root)


def user_features(features: dict[str, dict]) -> dict[str, dict]:
    """The dataset's own features, without the columns lerobot adds."""
    return {k: v for k, v in features.items() if k not in LEROBOT_COLUMNS}


def write_episode(dataset, episode: dict[str, np.ndarray], task: str) -> None:
    """Append one complete episode: `episode[name]` is an array (T, *shape) per feature."""
    features = user_features(dataset.features)
    missing = sorted(set(features) - set(episode))
    if missing:
        raise ValueError(f"episode lacks features {missing}")
    length = len(next(iter(episode.values())))
    columns = {}
    for name, ft in features.items():
        values = np.asarray(episode[name], dtype=ft["dtype"]).reshape((length, *ft["shape"]))
        columns[name] = values
    for t in range(length):
        frame: dict[str, Any] = {name: values[t] for name, values in columns.items()}
        frame["task"] = task
        dataset.add_frame(frame)
    with _no_image_embedding(dataset):
        dataset.save_episode()


@contextlib.contextmanager
def _no_image_embedding(dataset):
    """lerobot 0.4.4's `save_episode` runs `embed_images`, a row-by-row `datasets.map` that only
    changes image columns; on a state-only dataset it returns its input and costs ~90 % of the write
    time, so it is skipped while saving such a dataset's episode."""
    import lerobot.datasets.lerobot_dataset as lerobot_dataset

    has_images = any(ft["dtype"] in ("image", "video") for ft in dataset.features.values())
    original = lerobot_dataset.embed_images
    if not has_images:
        lerobot_dataset.embed_images = lambda hf_dataset: hf_dataset
    try:
        yield
    finally:
        lerobot_dataset.embed_images = original


def discard_partial_episode(dataset) -> None:
    """Forget frames added since the last `save_episode` (an interrupted write)."""
    if dataset.episode_buffer is not None and dataset.episode_buffer["size"] > 0:
        dataset.clear_episode_buffer(delete_images=False)


# --- collection metadata -------------------------------------------------------------------------


def read_collection_meta(root: str | Path) -> dict:
    path = Path(root) / COLLECTION_META
    return json.loads(path.read_text()) if path.is_file() else {}


def write_collection_meta(root: str | Path, meta: dict) -> None:
    path = Path(root) / COLLECTION_META
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(meta, indent=2, default=str) + "\n")


# --- reading -------------------------------------------------------------------------------------


def read_info(root: str | Path) -> dict:
    """lerobot's `load_info` (feature shapes as tuples), with a clear error where there is none."""
    from lerobot.datasets.utils import load_info

    if not (Path(root) / "meta" / "info.json").is_file():
        raise FileNotFoundError(f"{root} is not a LeRobot dataset (no meta/info.json)")
    return load_info(Path(root))


def data_files(root: str | Path) -> list[Path]:
    return sorted((Path(root) / "data").glob("chunk-*/file-*.parquet"))


def episode_meta_files(root: str | Path) -> list[Path]:
    return sorted((Path(root) / "meta" / "episodes").glob("chunk-*/file-*.parquet"))


def column_to_numpy(column) -> np.ndarray:
    """A pyarrow column (scalars or fixed-size lists) as a numpy array (N,) or (N, k)."""
    import pyarrow as pa

    column = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    if pa.types.is_fixed_size_list(column.type) or pa.types.is_list(column.type):
        flat = column.flatten().to_numpy(zero_copy_only=False)
        return flat.reshape(len(column), -1)
    return column.to_numpy(zero_copy_only=False)


def frames_from_table(table) -> dict[str, np.ndarray]:
    """A pyarrow table of frames as numpy columns in index order; shape-(1,) features as (N, 1)."""
    frames = {}
    for name in table.column_names:
        values = column_to_numpy(table.column(name))
        if name not in LEROBOT_COLUMNS and values.ndim == 1:
            values = values[:, None]
        frames[name] = values
    order = np.argsort(frames["index"], kind="stable")
    return {name: values[order] for name, values in frames.items()}


def read_frames(root: str | Path) -> dict[str, np.ndarray]:
    """Every frame of the dataset, column by column, in index order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = data_files(root)
    if not files:
        raise FileNotFoundError(f"{root}: no data files under data/ (an empty or unfinished dataset)")
    table = pa.concat_tables([pq.read_table(f) for f in files])
    return frames_from_table(table)


def iter_episodes(root: str | Path) -> Iterator[dict[str, np.ndarray]]:
    """The dataset's episodes in order, each a dict of (T, ...) arrays (features and lerobot columns)."""
    frames = read_frames(root)
    episode_index = frames["episode_index"]
    for ep in np.unique(episode_index):
        mask = episode_index == ep
        yield {name: values[mask] for name, values in frames.items()}


def read_tasks(root: str | Path) -> list[str]:
    """The task strings in task-index order, from lerobot's `load_tasks` (indexed by the task)."""
    from lerobot.datasets.utils import load_tasks

    return list(load_tasks(Path(root)).sort_values("task_index").index)
