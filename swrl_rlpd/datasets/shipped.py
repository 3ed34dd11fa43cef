"""Where the small demonstration datasets shipped with the project live (`datasets/` at the
repository root: `<object>_manual` per object, the Manual controller's; `<object>_tilted` for the
valves, the exploratory demonstrations of policies/tilted.py; `<object>_paperforce` for the valves,
the Manual controller's under the paper's printed delta-F set; `bash datasets/regenerate.sh`
rebuilds them)."""

from __future__ import annotations

from pathlib import Path

SHIPPED_ROOT = Path(__file__).resolve().parents[2] / "datasets"
DEMONSTRATIONS = ("manual", "tilted", "paperforce")


def shipped_dataset(object_name: str, demonstrations: str = "manual") -> Path | None:
    """`datasets/<object>_<demonstrations>` when it holds a finalized dataset, else None."""
    if demonstrations not in DEMONSTRATIONS:
        raise ValueError(f"demonstrations must be one of {', '.join(DEMONSTRATIONS)}, got {demonstrations!r}")
    path = SHIPPED_ROOT / f"{object_name}_{demonstrations}"
    return path if (path / "meta" / "info.json").is_file() else None
