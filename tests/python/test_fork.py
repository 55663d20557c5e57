"""A forked child keeps working with what its parent made (issue 28's persistent pool).

The batch's copies and the pair kernel run on a pool of threads kept for the object's
life. A child made by ``os.fork`` (``multiprocessing``'s default start method on Linux)
inherits the objects but none of the threads: a call that waited for them hung for
ever, where the base (threads spawned per call) just worked. Each check runs in its
own interpreter under a timeout, so a hang fails the test instead of the run.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")

# The child steps the inherited object, compares with the parent's own next step, and
# drops it (which must not join the parent's workers either).
_SCRIPT = """
import os, signal, warnings
import numpy as np
import swarmsmc as sw
from swarmsmc.envs import SwarmVectorEnv
warnings.filterwarnings("ignore")

def make():
{make}

def step(obj):
{step}

obj = make()
step(obj)
r, w = os.pipe()
pid = os.fork()
if pid == 0:
    signal.alarm(30)
    os.close(r)
    got = step(obj)
    del obj
    os.write(w, got.tobytes())
    os._exit(0)
os.close(w)
got = b""
while chunk := os.read(r, 1 << 16):
    got += chunk
_, status = os.waitpid(pid, 0)
assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, f"child: status {{status}}"
want = step(obj)
assert got == want.tobytes(), "the child's step differs from the parent's"
print("ok")
"""

_CASES = {
    "vector-env": (
        'e = SwarmVectorEnv("tracking", 4, threads=2)\ne.reset(seed=1)\nreturn e',
        "o, *_ = obj.step(np.full(obj.action_space.shape, 0.3))\nreturn np.asarray(o)",
    ),
    "simulator-kernel": (
        'sc = sw.Scenario.builtin("tracking").replace(**{"swarm.count": 100, '
        '"swarm.spawn.radius": 500.0, "sim.duration": 30.0})\n'
        "return sw.Simulator(sc, threads=2)",
        "obj.step(30)\nreturn np.asarray(obj.positions)",
    ),
}


@pytest.mark.parametrize("case", sorted(_CASES))
def test_a_forked_child_steps_what_its_parent_made(case):
    make, step = _CASES[case]
    src = _SCRIPT.format(
        make=textwrap.indent(make, "    "),
        step=textwrap.indent(step, "    "),
    )
    p = subprocess.run([sys.executable, "-c", src], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr[-2000:]
