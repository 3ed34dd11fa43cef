"""A local Ray instance of our own gets an authentication token (Ray >= 2.61 starts none without
one), unless the user has a token or turned authentication off."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import textwrap

import pytest

from swrl_rlpd.executor import _token_for_a_local_instance

AUTH = ("RAY_AUTH_MODE", "RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH")


@pytest.fixture
def no_token(monkeypatch, tmp_path):
    for key in AUTH:
        monkeypatch.delenv(key, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))  # no ~/.ray/auth_token
    return monkeypatch


def test_a_fresh_private_token_file_is_named_for_the_instance(no_token):
    _token_for_a_local_instance()
    path = os.environ["RAY_AUTH_TOKEN_PATH"]
    try:
        token = open(path).read()
        assert len(token) == 64 and int(token, 16) >= 0
        assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    finally:
        os.remove(path)
        del os.environ["RAY_AUTH_TOKEN_PATH"]


@pytest.mark.parametrize("setting", [("RAY_AUTH_MODE", "disabled"), ("RAY_AUTH_TOKEN", "abc"), ("home", "")])
def test_the_users_own_token_or_choice_is_kept(no_token, tmp_path, setting):
    key, value = setting
    if key == "home":
        (tmp_path / ".ray").mkdir()
        (tmp_path / ".ray" / "auth_token").write_text("mine")
    else:
        no_token.setenv(key, value)
    _token_for_a_local_instance()
    assert "RAY_AUTH_TOKEN_PATH" not in os.environ


def test_no_address_starts_our_own_instance_even_where_a_stopped_cluster_is_named(no_token):
    """A killed `ray start` leaves its address in /tmp/ray/ray_current_cluster; `ray.init()` with no
    address would join it and wait on a GCS that is gone. Run in a child process: a Ray driver keeps
    the first token it used, which would break the test cluster of tests/test_scale_ray.py."""
    no_token.delenv("RAY_ADDRESS", raising=False)
    child = textwrap.dedent("""
        import os, ray
        from ray._private import services
        from swrl_rlpd.executor import BackendConfig, open_executor
        services.find_bootstrap_address = lambda temp_dir: "127.0.0.1:9"  # a stopped cluster: nothing listens
        try:
            with open_executor(BackendConfig(backend="ray"), 1) as executor:
                print("RESULT", list(executor.map(lambda _, x: -x, [1, 2])), ray.is_initialized())
            print("AFTER", ray.is_initialized())
        finally:
            os.remove(os.environ["RAY_AUTH_TOKEN_PATH"])
    """)
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=180)
    assert "RESULT [-1, -2] True" in out.stdout, out.stdout + out.stderr
    assert "AFTER False" in out.stdout
