"""The CBiRRT planning baseline on OMPL (the `planning` extra); `baseline_module()` loads it for the
commands that run it, which work without OMPL until then."""


def baseline_module():
    """swrl_rlpd.planning.baseline, or a ValueError saying how to install OMPL."""
    try:
        from swrl_rlpd.planning import baseline
    except ModuleNotFoundError as err:
        if err.name != "ompl":
            raise
        raise ValueError("the planning baseline needs OMPL: pip install -e '.[planning]' (make install does)") from err
    return baseline
