"""The 1 kHz hybrid force/motion controller: the C++ core behind the checked Python API.

`import mujoco` must come first: the extension links libmujoco by soname and reuses the copy that the
mujoco package has already loaded.
"""

from __future__ import annotations

import mujoco  # noqa: F401  (loads libmujoco for the extension)

from swrl_rlpd.envs.controller import _hybrid_controller
from swrl_rlpd.envs.controller.interface import (
    STATUS_OK,
    ControllerBase,
    ControllerConfig,
    SimulationDiverged,
    check_ticks,
)
from swrl_rlpd.envs.controller.numpy_twin import NumpyHybridController

__all__ = ["HybridController", "NumpyHybridController", "ControllerConfig", "SimulationDiverged"]


class HybridController(ControllerBase):
    """The controller with its per-tick work in C++ (`step(n)` runs n physics ticks without Python)."""

    def _make_core(self, model, data, *args):
        return _hybrid_controller.HybridCore(model._address, data._address, *args)

    def set_target(self, pos, quat, vel, force, n_ticks: int) -> None:
        # The hot path (100 Hz per env): the C++ core checks the arrays itself, with the same
        # ValueErrors as ControllerBase.set_target, at a fraction of the cost.
        self._core.set_target(pos, quat, vel, force, check_ticks("n_ticks", n_ticks))

    def step_to(self, target, n_ticks: int) -> None:
        # one crossing per policy step; the core checks the packed target as set_target does
        status, done = self._core.step_to(target, check_ticks("n_ticks", n_ticks))
        if status != STATUS_OK:
            self._diverged(status, done, n_ticks)

    def read_state(self, out) -> None:
        self._core.read_state(out)  # also per step: the C++ core checks the buffer itself
