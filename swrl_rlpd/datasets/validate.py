"""`swrl-rlpd dataset validate`: is a dataset on disk what swrl_rlpd's schema says it is?

Checks, each reported as one readable line naming the file, feature, episode or frame:
metadata (format v3.0, fps), features against `schema.lerobot_features` (names, dtypes, shapes),
every data file readable with the declared column types and widths, meta/stats.json present, no NaN or inf, totals and episode
boundaries consistent with meta/episodes, frame indices and timestamps monotonic at 1/fps, and done
flags consistent (done = terminated or truncated, set on the last frame of every episode only),
and the flat `action` equal to what the split action columns give (schema.flat_action_column).

Warnings (`dataset_warnings`) are what leaves the dataset usable but less traceable: a missing
meta/swrl_rlpd.json (tools such as `lerobot-edit-dataset` write datasets without it).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from swrl_rlpd.datasets import lerobot_io, schema

CODEBASE_VERSION = "v3.0"
TIMESTAMP_TOLERANCE_S = 1e-4  # lerobot's own default tolerance


def _expected_features(features: dict) -> dict:
    """The schema for this dataset's shape: n_R and the case keys are read from the dataset."""
    n_redundant = int(features.get(schema.ACTION_REDUNDANT, {}).get("shape", [0])[0])
    case_keys = list(features.get(schema.CASE_PARAMS, {}).get("names") or [])
    return schema.lerobot_features(n_redundant, case_keys)


def check_features(features: dict) -> list[str]:
    problems = []
    own = lerobot_io.user_features(features)
    expected = _expected_features(features)
    for name in sorted(set(expected) - set(own)):
        problems.append(f"feature {name!r} is missing (schema.py declares it)")
    for name in sorted(set(own) - set(expected)):
        problems.append(f"feature {name!r} is not in schema.py")
    for name in sorted(set(own) & set(expected)):
        got, want = own[name], expected[name]
        if got["dtype"] != want["dtype"]:
            problems.append(f"feature {name!r}: dtype {got['dtype']}, schema.py wants {want['dtype']}")
        if tuple(got["shape"]) != tuple(want["shape"]):
            problems.append(
                f"feature {name!r}: shape {tuple(got['shape'])}, schema.py wants {tuple(want['shape'])}"
            )
        elif name != schema.CASE_PARAMS and list(got.get("names") or []) != list(want["names"]):
            problems.append(f"feature {name!r}: names {got.get('names')}, schema.py wants {want['names']}")
    return problems


def _arrow_value_type(column_type):
    import pyarrow as pa

    while pa.types.is_list(column_type) or pa.types.is_fixed_size_list(column_type):
        column_type = column_type.value_type
    return column_type


def _read_data_files(root: Path, features: dict) -> tuple[list, list[str]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables, problems = [], []
    files = lerobot_io.data_files(root)
    if not files:
        problems.append("no data files under data/ (an empty or unfinished dataset)")
    for path in files:
        rel = path.relative_to(root)
        try:
            table = pq.read_table(path)
        except (pa.ArrowException, OSError) as err:
            problems.append(f"{rel}: unreadable parquet file (truncated or corrupt): {err}")
            continue
        for name, ft in features.items():
            if ft["dtype"] in ("image", "video", "string"):
                continue
            if name not in table.column_names:
                problems.append(f"{rel}: column {name!r} is missing")
                continue
            got = _arrow_value_type(table.schema.field(name).type)
            want = pa.from_numpy_dtype(np.dtype(ft["dtype"]))
            if got != want:
                problems.append(f"{rel}: column {name!r} is stored as {got}, the dataset declares {want}")
            width = int(np.prod(ft["shape"]))
            stored = lerobot_io.column_to_numpy(table.column(name))
            stored_width = stored.shape[1] if stored.ndim == 2 else 1
            if len(stored) and stored_width != width:
                problems.append(
                    f"{rel}: column {name!r} stores {stored_width} values per frame, the dataset declares "
                    f"shape {tuple(ft['shape'])} ({width})"
                )
        tables.append(table)
    return tables, problems


def _where(frames: dict, row: int) -> str:
    return f"index {int(frames['index'][row])} (episode {int(frames['episode_index'][row])}, frame {int(frames['frame_index'][row])})"


def check_values(frames: dict, features: dict) -> list[str]:
    problems = []
    for name in lerobot_io.user_features(features):
        values = frames.get(name)
        if values is None or not np.issubdtype(values.dtype, np.floating):
            continue
        bad_rows = np.flatnonzero(~np.isfinite(values.reshape(len(values), -1)).all(axis=1))
        if len(bad_rows):
            problems.append(
                f"feature {name!r}: {len(bad_rows)} frames hold NaN or inf, first at {_where(frames, bad_rows[0])}"
            )
    return problems


def check_flat_action(frames: dict, n_force: int) -> list[str]:
    if not all(k in frames for k in (schema.ACTION, schema.ACTION_FORCE, schema.ACTION_REDUNDANT)):
        return []  # a missing feature is check_features' finding
    expected = schema.flat_action_column(frames, n_force)
    if expected.shape != frames[schema.ACTION].shape:
        return []  # a wrong width is check_features' finding
    bad_rows = np.flatnonzero((frames[schema.ACTION] != expected).any(axis=1))
    if not len(bad_rows):
        return []
    return [(
        f"feature {schema.ACTION!r} disagrees with {schema.ACTION_FORCE!r} and {schema.ACTION_REDUNDANT!r} on "
        f"{len(bad_rows)} frames, first at {_where(frames, bad_rows[0])}: it must be [bin centre of the force index "
        f"among {n_force} choices, the S_R accelerations]"
    )]


def dataset_warnings(root: str | Path) -> list[str]:
    """What is not wrong but worth knowing about the dataset at `root`."""
    if not (Path(root) / lerobot_io.COLLECTION_META).is_file():
        return [(
            f"{lerobot_io.COLLECTION_META} is missing (tools such as lerobot-edit-dataset drop it): the env id, "
            f"case keys and seeds the data came from are unknown, and {schema.ACTION!r} is checked against the "
            f"env's default {schema.n_force({})} force choices"
        )]
    return []


def check_episodes(root: Path, frames: dict, info: dict) -> list[str]:
    """Totals, boundaries against meta/episodes, frame indices, timestamps, done flags."""
    import pyarrow.parquet as pq

    problems = []
    n = len(frames["index"])
    if info.get("total_frames") != n:
        problems.append(f"meta/info.json says {info.get('total_frames')} frames, the data files hold {n}")
    if not np.array_equal(frames["index"], np.arange(n)):
        problems.append("the global frame index is not 0..N-1 without gaps")
    episode_ids = np.unique(frames["episode_index"])
    if info.get("total_episodes") != len(episode_ids):
        problems.append(
            f"meta/info.json says {info.get('total_episodes')} episodes, the data files hold {len(episode_ids)}"
        )
    boundaries = {}
    meta_files = lerobot_io.episode_meta_files(root)
    if not meta_files:
        problems.append("meta/episodes holds no episode metadata (the dataset was never finalized)")
    for path in meta_files:
        try:
            table = pq.read_table(path, columns=["episode_index", "dataset_from_index", "dataset_to_index"])
        except Exception as err:  # noqa: BLE001 - any failure to read is the finding
            problems.append(f"{path.relative_to(root)}: unreadable episode metadata: {err}")
            continue
        for ep, start, stop in zip(*(table.column(c).to_pylist() for c in table.column_names)):
            boundaries[ep] = (start, stop)
    fps = float(info.get("fps", lerobot_io.FPS))
    done_keys = (schema.DONE, schema.TERMINATED, schema.TRUNCATED)
    have_done = all(k in frames for k in done_keys)
    for ep in episode_ids:
        rows = np.flatnonzero(frames["episode_index"] == ep)
        label = f"episode {int(ep)}"
        if ep not in boundaries:
            if meta_files:
                problems.append(f"{label}: not listed in meta/episodes")
        elif boundaries[ep] != (int(frames["index"][rows[0]]), int(frames["index"][rows[-1]]) + 1):
            problems.append(
                f"{label}: meta/episodes says frames {boundaries[ep][0]}..{boundaries[ep][1]}, the data "
                f"holds {int(frames['index'][rows[0]])}..{int(frames['index'][rows[-1]]) + 1}"
            )
        if np.any(np.diff(rows) != 1):
            problems.append(f"{label}: its frames are not contiguous")
        if not np.array_equal(frames["frame_index"][rows], np.arange(len(rows))):
            problems.append(f"{label}: frame_index is not 0..{len(rows) - 1}")
        stamps = frames["timestamp"][rows].astype(np.float64)
        if np.any(np.diff(stamps) <= 0):
            problems.append(f"{label}: timestamps are not strictly increasing")
        elif np.max(np.abs(stamps - np.arange(len(rows)) / fps)) > TIMESTAMP_TOLERANCE_S:
            problems.append(f"{label}: timestamps drift from frame_index / fps ({fps:g})")
        if have_done:
            done, term, trunc = (frames[k][rows, 0].astype(bool) for k in done_keys)
            if np.any(done != (term | trunc)):
                problems.append(f"{label}: next.done differs from next.terminated or next.truncated")
            if not done[-1]:
                problems.append(f"{label}: the last frame is not marked done")
            if np.any(done[:-1]):
                problems.append(f"{label}: done is set before the last frame (frame {int(np.argmax(done))})")
    stray = sorted(set(boundaries) - {int(e) for e in episode_ids})
    if stray:
        problems.append(f"meta/episodes lists episodes {stray} that have no frames")
    return problems


def validate_dataset(root: str | Path) -> list[str]:
    """Every problem found in the dataset at `root` (an empty list: the dataset is valid)."""
    import pyarrow as pa

    root = Path(root)
    try:
        info = lerobot_io.read_info(root)
    except (FileNotFoundError, json.JSONDecodeError) as err:
        return [f"meta/info.json: {err}"]
    problems = []
    if info.get("codebase_version") != CODEBASE_VERSION:
        problems.append(f"format {info.get('codebase_version')}, expected LeRobot {CODEBASE_VERSION}")
    if info.get("fps") != lerobot_io.FPS:
        problems.append(f"fps {info.get('fps')}, swrl_rlpd datasets are recorded at {lerobot_io.FPS}")
    features = info.get("features", {})
    if not (root / "meta" / "stats.json").is_file():
        problems.append("meta/stats.json is missing (lerobot's normalisation statistics, written by finalize)")
    problems += check_features(features)
    tables, file_problems = _read_data_files(root, features)
    problems += file_problems
    if file_problems or not tables:
        return problems  # frame checks on a partial read would only repeat these findings
    frames = lerobot_io.frames_from_table(pa.concat_tables(tables))
    problems += check_values(frames, features)
    problems += check_flat_action(frames, schema.n_force(lerobot_io.read_collection_meta(root)))
    problems += check_episodes(root, frames, info)
    return problems
