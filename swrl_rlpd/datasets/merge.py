"""`swrl-rlpd dataset merge A B OUT`: one dataset from several with the same features.

The frames are copied by lerobot's own aggregation (`aggregate_datasets`), which re-indexes
episodes and frames and merges tasks and statistics; `meta/swrl_rlpd.json` of the result lists
each source's collection record, so the merged data stays traceable.
"""

from __future__ import annotations

from pathlib import Path

from swrl_rlpd.datasets import lerobot_io


def merge_datasets(sources: list[str | Path], out: str | Path) -> int:
    """Merge `sources` into a new dataset at `out`; returns its number of episodes."""
    from lerobot.datasets.aggregate import aggregate_datasets

    sources = [Path(s) for s in sources]
    out = Path(out)
    if len(sources) < 2:
        raise ValueError("merge needs at least two source datasets")
    if lerobot_io.is_nonempty_dir(out):
        raise FileExistsError(f"{out} exists and is not empty; merge into a new folder")
    resolved = [s.resolve() for s in sources]
    repeated = sorted({str(s) for s, r in zip(sources, resolved) if resolved.count(r) > 1})
    if repeated:
        raise ValueError(f"merge got the same dataset more than once ({', '.join(repeated)}): its episodes would be duplicated")
    infos = [lerobot_io.read_info(s) for s in sources]
    objects = {str(s): lerobot_io.read_collection_meta(s).get("object_name") for s in sources}
    if len({o for o in objects.values() if o}) > 1:
        raise ValueError(
            "merge refuses datasets of different objects: "
            + ", ".join(f"{s} ({o})" for s, o in objects.items())
            + "; a dataset holds one object's task"
        )
    first = lerobot_io.user_features(infos[0]["features"])
    for source, info in zip(sources[1:], infos[1:]):
        other = lerobot_io.user_features(info["features"])
        if other != first:
            differing = sorted(k for k in set(first) | set(other) if first.get(k) != other.get(k))
            raise ValueError(
                f"{sources[0]} and {source} have different features ({differing}); only datasets of "
                "the same env (same n_R and case keys) can be merged"
            )
        if info["fps"] != infos[0]["fps"]:
            raise ValueError(f"{sources[0]} and {source} have different fps")
    if out.is_dir():
        out.rmdir()  # lerobot creates the folder itself and refuses an existing one
    lerobot_io.quiet()
    aggregate_datasets(
        repo_ids=[lerobot_io.repo_id_for(s) for s in sources],
        aggr_repo_id=lerobot_io.repo_id_for(out),
        roots=sources,
        aggr_root=out,
    )
    metas = [lerobot_io.read_collection_meta(s) for s in sources]
    merged = {k: v for k, v in metas[0].items() if all(m.get(k) == v for m in metas)}
    merged.pop("commands", None)
    merged.pop("seeds", None)
    merged["merged_from"] = [{"path": lerobot_io.portable_path(s), **m} for s, m in zip(sources, metas)]
    lerobot_io.write_collection_meta(out, merged)
    return int(lerobot_io.read_info(out)["total_episodes"])
