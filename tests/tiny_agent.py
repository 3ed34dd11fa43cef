"""The smallest TQC network sizes the tests train with (`agent_config_for(preset, **TINY)`): fast
enough for a test's few hundred updates, every code path of the real sizes."""

TINY = dict(lstm_hidden=8, actor_hidden=(16,), critic_hidden=(16,), n_critics=2, n_quantiles=5, drop_per_critic=1, batch_size=16)
