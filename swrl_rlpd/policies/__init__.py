"""Hand-written policies over the env's action space (the paper's Manual rule), read by collection,
learners (SwRL-S_R's force) and evaluation alike; they depend only on `swrl_rlpd.envs`."""
