"""Tests leave the user's machine alone (issue 23): every test, and the processes it starts,
sees a HOME and XDG folders of a temporary home of the test session's."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

from tests.conftest import PRIVATE


def test_home_and_xdg_folders_are_the_session_s_own():
    tmp = tempfile.gettempdir()
    for key, _ in PRIVATE:
        assert os.environ[key].startswith(tmp) and "seam-test-home-" in os.environ[key], key
    code = "import json, os; print(json.dumps({k: os.environ.get(k) for k in %r}))" % [k for k, _ in PRIVATE]
    child = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout)
    assert child == {k: os.environ[k] for k, _ in PRIVATE}  # a subprocess sees them too
    from core.transition.database import default_cache_dir

    assert str(default_cache_dir()).startswith(os.environ["XDG_CACHE_HOME"])
