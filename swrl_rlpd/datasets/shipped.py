"""Where the small Manual-controller datasets shipped with the project live (`datasets/` at the
repository root, one `<object>_manual` per object; `bash datasets/regenerate.sh` rebuilds them)."""

from __future__ import annotations

from pathlib import Path

SHIPPED_ROOT = Path(__file__).resolve().parents[2] / "datasets"


def shipped_dataset(object_name: str) -> Path | None:
    """`datasets/<object>_manual` when it holds a finalized dataset, else None."""
    path = SHIPPED_ROOT / f"{object_name}_manual"
    return path if (path / "meta" / "info.json").is_file() else None
