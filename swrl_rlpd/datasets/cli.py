"""`swrl-rlpd dataset info|validate|repair|export-hdf5|import-hdf5|export-minari|import-minari|merge|publish`."""

from __future__ import annotations

import json


def _info(args) -> int:
    from swrl_rlpd.datasets.info import dataset_summary, format_summary

    summary = dataset_summary(args.path)
    print(json.dumps(summary, indent=2) if args.json else format_summary(summary))
    return 0


def _validate(args) -> int:
    from swrl_rlpd.datasets.validate import dataset_warnings, validate_dataset

    for warning in dataset_warnings(args.path):
        print(f"{args.path}: warning: {warning}")
    problems = validate_dataset(args.path)
    if problems:
        print(f"{args.path}: {len(problems)} problem(s):")
        for problem in problems:
            print(f"  - {problem}")
        return 1
    print(f"{args.path}: valid")
    return 0


def _repair(args) -> int:
    from swrl_rlpd.datasets.repair import repair_dataset

    report = repair_dataset(args.path)
    if not report.repaired:
        print(f"{args.path}: nothing to repair ({report.kept} episodes, stock lerobot opens it)")
        return 0
    print(
        f"{args.path}: repaired: {report.kept} episodes kept ({report.from_journal} recovered from the "
        f"collection journal); dropped the torn tail: files {report.dropped_files or 'none'}, incomplete "
        f"episodes {report.dropped_episodes or 'none'}; the old folder is in {report.backup}"
    )
    return 0


def _export(args) -> int:
    from swrl_rlpd.datasets.hdf5 import export_hdf5

    print(f"wrote {export_hdf5(args.path, args.out)} demos to {args.out}")
    return 0


def _import(args) -> int:
    from swrl_rlpd.datasets.hdf5 import import_hdf5

    print(f"wrote {import_hdf5(args.h5, args.path)} episodes to {args.path}")
    return 0


def _minari_io():
    try:
        from swrl_rlpd.datasets import minari_io
    except ModuleNotFoundError as err:
        if err.name != "minari":
            raise
        raise ValueError(
            'export-minari and import-minari need Minari: pip install -e ".[minari]" (make install does), or pip install "minari[hdf5]==0.5.4"'
        ) from err
    return minari_io


def _export_minari(args) -> int:
    n = _minari_io().export_minari(args.path, args.dataset_id, args.episodes, args.author, args.author_email, args.code_permalink)
    print(f"wrote {n} episodes to the Minari dataset {args.dataset_id}")
    return 0


def _import_minari(args) -> int:
    print(f"wrote {_minari_io().import_minari(args.dataset_id, args.path)} episodes to {args.path}")
    return 0


def _merge(args) -> int:
    from swrl_rlpd.datasets.merge import merge_datasets

    print(f"wrote {merge_datasets(args.sources, args.out)} episodes to {args.out}")
    return 0


def _publish(args) -> int:
    from swrl_rlpd.datasets.publish import publish

    plan = publish(args.path, args.repo_id, args.private, args.license, args.dry_run)
    visibility = "private" if plan["private"] else "public"
    if args.dry_run:
        print(f"dry run: would push {len(plan['files'])} files to {visibility} dataset {plan['repo_id']}:")
        for name in plan["files"]:
            print(f"  {name}")
        print("with this dataset card (README.md):\n")
        print(plan["card"])
    else:
        print(f"pushed {len(plan['files'])} files to https://huggingface.co/datasets/{plan['repo_id']}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("dataset", help="inspect, validate, convert, merge, publish datasets")
    sub = parser.add_subparsers(dest="dataset_command", required=True)

    p = sub.add_parser("info", help="episodes, frames, features, tasks, success rate, articulation")
    p.add_argument("path")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_info)

    p = sub.add_parser("validate", help="check schema, dtypes, values, boundaries; non-zero exit if invalid")
    p.add_argument("path")
    p.set_defaults(func=_validate)

    p = sub.add_parser("repair", help="rebuild a dataset a killed collection left unreadable (drops only the torn tail)")
    p.add_argument("path")
    p.set_defaults(func=_repair)

    p = sub.add_parser("export-hdf5", help="write the dataset as HDF5 in the robomimic layout")
    p.add_argument("path")
    p.add_argument("out", help="output .h5 file")
    p.set_defaults(func=_export)

    p = sub.add_parser("import-hdf5", help="a new dataset from an HDF5 file written by export-hdf5")
    p.add_argument("h5", help="input .h5 file")
    p.add_argument("path", help="new dataset folder")
    p.set_defaults(func=_import)

    minari_root = "Minari's local datasets: MINARI_DATASETS_PATH, else ~/.minari/datasets"
    p = sub.add_parser("export-minari", help=f"write the dataset as a Minari dataset (flat-action env) in {minari_root}")
    p.add_argument("path")
    p.add_argument("dataset_id", help="Minari id, e.g. swrl_rlpd/handwheel-manual-v0")
    p.add_argument("--episodes", type=int, default=None, help="only the first N episodes (default: all)")
    p.add_argument("--author", default=None)
    p.add_argument("--author-email", default=None)
    p.add_argument("--code-permalink", default=None, help="link to the versioned code that made the data")
    p.set_defaults(func=_export_minari)

    p = sub.add_parser("import-minari", help=f"a new dataset from a Minari dataset written by export-minari, in {minari_root}")
    p.add_argument("dataset_id", help="Minari id")
    p.add_argument("path", help="new dataset folder")
    p.set_defaults(func=_import_minari)

    p = sub.add_parser("merge", help="merge datasets with the same features: merge A B [C ...] OUT")
    p.add_argument("sources", nargs="+", help="two or more dataset folders")
    p.add_argument("out", help="new dataset folder")
    p.set_defaults(func=_merge)

    p = sub.add_parser("publish", help="push to the Hugging Face Hub with a dataset card")
    p.add_argument("path")
    p.add_argument("--repo-id", required=True, help="USER/NAME on the Hub")
    p.add_argument("--private", action="store_true")
    p.add_argument("--license", default="apache-2.0", help="a Hub license id (default: apache-2.0)")
    p.add_argument("--dry-run", action="store_true", help="list what would be uploaded; no network")
    p.set_defaults(func=_publish)
