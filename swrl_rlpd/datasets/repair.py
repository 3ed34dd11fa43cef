"""`swrl-rlpd dataset repair PATH`: rebuild a dataset that a killed collection left unreadable.

What survives a kill: every episode in a parquet file that was closed (it has its footer) and
every episode in the collection journal (datasets/journal.py), which the collector writes before
lerobot sees the episode. What is lost is only the torn tail: the episode that was running, and
nothing else. The repair
1. reads the features from `meta/info.json` (or, when the kill tore it, from the journal's header),
   the episodes from every readable data file (an episode
   counts when its frames run 0..T-1 and its last frame is done), and the journal;
2. writes those episodes, in episode order, into a new dataset next to the old one with lerobot's
   own writer, carries `meta/swrl_rlpd.json` over (seeds of the kept episodes only), and checks that
   stock lerobot opens it with that many episodes;
3. moves the old folder to `<path>.before-repair` and the new one into its place.
A dataset that stock lerobot opens and that has no journal is left alone ("nothing to repair").
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from swrl_rlpd.datasets import journal, lerobot_io, schema


@dataclass
class RepairReport:
    root: Path
    kept: int  # episodes in the repaired dataset
    from_journal: int  # of which recovered from the journal
    dropped_files: list[str] = field(default_factory=list)  # unreadable data files (the torn tail)
    dropped_episodes: list[int] = field(default_factory=list)  # incomplete episodes found in readable files
    backup: Path | None = None
    repaired: bool = True


def _loads_with_lerobot(root: Path) -> int | None:
    """The episode count stock lerobot reports, or None when it cannot open the dataset."""
    try:
        return int(lerobot_io.open_dataset(root).meta.total_episodes)
    except Exception:  # noqa: BLE001 - any failure to open means "needs repair"
        return None


def _readable_episodes(root: Path, features: dict) -> tuple[dict[int, dict[str, np.ndarray]], list[str], list[int]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables, dropped_files = [], []
    for path in lerobot_io.data_files(root):
        try:
            tables.append(pq.read_table(path))
        except (OSError, pa.ArrowException) as err:
            dropped_files.append(f"{path.relative_to(root)} ({type(err).__name__})")
    episodes, dropped = {}, []
    if not tables:
        return episodes, dropped_files, dropped
    frames = lerobot_io.frames_from_table(pa.concat_tables(tables, promote_options="default"))
    for ep in np.unique(frames["episode_index"]):
        mask = frames["episode_index"] == ep
        order = np.argsort(frames["frame_index"][mask], kind="stable")
        part = {name: values[mask][order] for name, values in frames.items()}
        complete = np.array_equal(part["frame_index"], np.arange(len(order))) and bool(part[schema.DONE][-1].all())
        if complete:
            episodes[int(ep)] = {name: part[name] for name in features}
        else:
            dropped.append(int(ep))
    return episodes, dropped_files, dropped


def repair_dataset(root: str | Path) -> RepairReport:
    root = Path(root)
    header = journal.read_header(root)
    try:
        info = lerobot_io.read_info(root)
    except (FileNotFoundError, json.JSONDecodeError):
        if header is None:
            raise ValueError(f"{root}: meta/info.json is missing or torn and there is no collection journal: "
                             "nothing says what the dataset holds; collect it again") from None
        info = {"features": header["features"]}  # lerobot's info.json was torn by the kill
    features = lerobot_io.user_features(info["features"])
    if _loads_with_lerobot(root) is not None and not journal.has_journal(root):
        return RepairReport(root, kept=int(info.get("total_episodes", 0)), from_journal=0, repaired=False)
    episodes, dropped_files, dropped = _readable_episodes(root, features)
    journaled = journal.read_episodes(root)
    recovered = 0
    for index, (episode, _seed) in journaled.items():
        if index not in episodes:
            episodes[index] = {name: episode[name] for name in features}
            recovered += 1
    dropped = [i for i in dropped if i not in episodes]
    if not episodes:
        raise ValueError(
            f"{root}: no complete episode survived (unreadable files: {dropped_files or 'none'}); "
            "nothing can be recovered, collect it again"
        )
    meta = lerobot_io.read_collection_meta(root)
    task = meta.get("task") or (header or {}).get("task") or lerobot_io.read_tasks(root)[0]
    order = sorted(episodes)
    new = root.with_name(root.name + ".repairing")
    shutil.rmtree(new, ignore_errors=True)
    declared = {k: {**v, "shape": tuple(v["shape"])} for k, v in features.items()}
    dataset = lerobot_io.create_dataset(new, declared, info.get("repo_id") or None)
    try:
        for index in order:
            lerobot_io.write_episode(dataset, episodes[index], task)
    finally:
        dataset.finalize()
    if meta:
        seeds = list(meta.get("seeds", []))
        for index, (_episode, seed) in journaled.items():
            seeds += [None] * (index + 1 - len(seeds))
            seeds[index] = seed
        meta["seeds"] = [seeds[i] if i < len(seeds) else None for i in order]
        meta["repaired"] = {"dropped_files": dropped_files, "dropped_episodes": dropped, "kept": len(order)}
        lerobot_io.write_collection_meta(new, meta)
    loaded = _loads_with_lerobot(new)
    if loaded != len(order):
        raise RuntimeError(f"repair of {root} produced a dataset lerobot reads as {loaded} episodes, not {len(order)}; "
                           f"the original is untouched, the attempt is in {new}")
    backup = root.with_name(root.name + ".before-repair")
    shutil.rmtree(backup, ignore_errors=True)
    root.rename(backup)
    new.rename(root)
    return RepairReport(root, len(order), recovered, dropped_files, dropped, backup)
