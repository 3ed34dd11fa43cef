"""swrl-rlpd: Subspace-wise Hybrid RL with RLPD-style mixed replay for articulated objects."""

__version__ = "0.1.0"

from swrl_rlpd.envs.registration import register_envs as _register_envs

_register_envs()
