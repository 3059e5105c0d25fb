"""``import hexa_gym.vector`` stays engine-free: no pybullet, no PyBullet env, no wrapper (issue 18 item 4)."""

from __future__ import annotations

import json
import subprocess
import sys


def test_import_hexa_gym_vector_loads_no_pybullet_env_or_wrapper():
    code = (
        "import json, sys; import hexa_gym.vector; from hexa_gym.vector import engine, env, params, protocol, tasks; "
        "print(json.dumps(sorted(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    modules = json.loads(out.splitlines()[-1])
    assert "hexa_gym.vector.env" in modules  # the probe did import the engine
    loaded = [
        m for m in modules if m.split(".")[0] == "pybullet" or m.startswith(("hexa_gym.envs", "hexa_gym.wrappers"))
    ]
    assert loaded == []
