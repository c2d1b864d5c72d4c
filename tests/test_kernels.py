"""The compiled core (flatservo_common.jit): compiled = interpreted bit for bit, and a cache that never runs stale code."""
import math
import os
import random
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

from flatservo_common import jit
from flatservo_common.world.wind import Wind, WindParams, drag_force, gust_next
from flatservo_sim import plant_kernels
from flatservo_sim.quadrotor import Quadrotor
from flatservo_common.world.vehicle import QuadrotorParams


def _args(rnd):
    s = tuple(rnd.uniform(-1.0, 1.0) for _ in range(12))
    u = (rnd.uniform(0.0, 20.0), rnd.uniform(-5, 5), rnd.uniform(-5, 5), rnd.uniform(-2, 2))
    c = tuple(rnd.uniform(0.0, 0.5) for _ in range(6))
    f = (rnd.uniform(-2, 2), rnd.uniform(-2, 2), rnd.uniform(-12, -8))
    return s, u, c, f


def test_compiled_kernels_give_the_interpreters_bits():
    """fastmath off and the arithmetic in the written order: numba's machine code and CPython agree exactly."""
    if not jit.ENABLED:
        return
    rnd = random.Random(7)
    for _ in range(300):
        s, u, c, f = _args(rnd)
        steps, ground = rnd.randint(1, 9), rnd.random() < 0.5
        got = plant_kernels.rk4_steps(s, *u, *c, *f, 1e-3, steps, ground)
        want = plant_kernels.rk4_steps.py_func(s, *u, *c, *f, 1e-3, steps, ground)  # the kernel run by CPython
        assert got == want
        n = np.asarray([[rnd.gauss(0, 1) for _ in range(3)] for _ in range(steps)])
        wargs = (s, *u, *c, 1.5, 9.81, 1e-3, steps, ground, (3.0, -1.0, 0.2), (0.1, 0.2, -0.1), 0.9995, 0.0316, (1.0, 1.0, 0.5), n, 0.0306)
        assert plant_kernels.rk4_wind_steps(*wargs) == plant_kernels.rk4_wind_steps.py_func(*wargs)
        g = tuple(rnd.uniform(-1, 1) for _ in range(11))
        assert gust_next(*g) == gust_next.py_func(*g)
        assert drag_force(*g[:7]) == drag_force.py_func(*g[:7])


def test_the_plant_integrates_eq1_as_the_textbook_rk4():
    """Quadrotor.step (compiled, unrolled) against step_reference (RK4 on `derivative`, eq. 1) with drag and a force."""
    rnd = random.Random(3)
    for _ in range(50):
        p = QuadrotorParams(drag=tuple(rnd.uniform(0, 0.3) for _ in range(6)))
        a, b = Quadrotor(p), Quadrotor(p)
        a.state = b.state = [rnd.uniform(-0.5, 0.5) for _ in range(12)]
        a.state[2] = b.state[2] = 10.0
        u = (rnd.uniform(8, 12), rnd.uniform(-1, 1), rnd.uniform(-1, 1), rnd.uniform(-1, 1))
        force = (rnd.uniform(-1, 1), rnd.uniform(-1, 1), rnd.uniform(-1, 1))
        a.step(u, 1e-3, force)
        b.step_reference(u, 1e-3, force)
        assert np.allclose(a.state, b.state, rtol=1e-13, atol=1e-15)


def test_wind_integrated_in_one_call_equals_the_step_by_step_wind():
    """step_wind over k steps = k single steps with Wind.step / Wind.force (the same gust draws, the drag on the
    velocity at each step's start)."""
    wp = WindParams.from_speed(6.0, 40.0, gusts=True)
    a, b = Quadrotor(), Quadrotor()
    a.state = b.state = [0.0, 0.0, 5.0, 0.02, -0.01, 0.3, 1.0, -0.5, 0.1, 0.0, 0.0, 0.0]
    wa, wb = Wind(wp, seed=11), Wind(wp, seed=11)
    rnd = random.Random(5)
    for _ in range(400):  # crosses several 4096-row blocks of draws
        u = (rnd.uniform(8, 12), rnd.uniform(-1, 1), rnd.uniform(-1, 1), rnd.uniform(-0.5, 0.5))
        k = rnd.randint(1, 40)
        for _ in range(k):
            s = a.state
            a.step(u, 1e-3, wa.force(wa.step(1e-3), (s[6], s[7], s[8])))
        b.step_wind(u, 1e-3, wb, steps=k)
        assert a.state == b.state and wa.gust == wb.gust
    assert a.sat.steps == b.sat.steps


def _run(tmp: Path, code: str, cache: Path) -> str:
    env = {**os.environ, "FLATSERVO_JIT_CACHE": str(cache), "PYTHONPATH": os.pathsep.join([str(tmp), os.environ.get("PYTHONPATH", "")])}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout.strip()


def test_a_changed_imported_kernel_is_compiled_again_never_loaded_stale(tmp_path):
    """numba's own cache stamps only the caller's file (mtime, size): change a kernel it imports from another file,
    keeping that file's size and mtime, and numba alone would load the old machine code. jit.kernel's cache
    directory is named after every imported flatservo file's bytes, so the new code runs."""
    if not jit.ENABLED:
        return
    pkg = tmp_path / "flatservo_jittest"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    dep = pkg / "dep.py"
    dep.write_text("from flatservo_common.jit import kernel\n\n\n@kernel\ndef k():\n    return 1.0\n")
    (pkg / "main.py").write_text(textwrap.dedent("""\
        from flatservo_common.jit import kernel
        from flatservo_jittest.dep import k


        @kernel
        def g(x):
            return x + k()
        """))
    cache = tmp_path / "cache"
    code = ("from flatservo_jittest.main import g\n"
            "print(g(1.0), sum(g.stats.cache_hits.values()), sum(g.stats.cache_misses.values()))")
    assert _run(tmp_path, code, cache) == "2.0 0 1"  # compiled, saved
    assert _run(tmp_path, code, cache) == "2.0 1 0"  # loaded from the cache
    st = dep.stat()
    dep.write_text(dep.read_text().replace("return 1.0", "return 5.0"))  # same size
    os.utime(dep, ns=(st.st_atime_ns, st.st_mtime_ns))  # same mtime
    assert dep.stat().st_size == st.st_size
    assert _run(tmp_path, code, cache) == "6.0 0 1"  # compiled again: the new code
    assert _run(tmp_path, code, cache) == "6.0 1 0"
    assert len(list(cache.iterdir())) == 4  # dep and main: each an old and a new directory


def test_module_files_follows_imports_transitively():
    files = {p.name for p in jit.module_files(plant_kernels.__file__, plant_kernels.__name__)}
    assert {"plant_kernels.py", "jit.py", "wind.py"} <= files


def test_the_flatness_law_compiled_gives_the_interpreters_bits():
    """flatness._control_step (the whole controller step: observer, eq. 3-5, eq. 28-35, tilt barrier, desaturation)
    and the flat map, compiled and run by CPython, on random states and references in both variants."""
    if not jit.ENABLED:
        return
    from flatservo_control import flatness as fl

    rows = QuadrotorParams().unmixer_rows
    rnd = random.Random(11)
    R = lambda n, s: tuple(rnd.uniform(-s, s) for _ in range(n))  # noqa: E731
    for i in range(400):
        state = (*R(2, 3), rnd.uniform(1, 8), *R(2, 0.6), *R(7, 2))
        s = rnd.choice((0.5, 3.0, 15.0))
        rz = (rnd.uniform(2, 8), *R(4, 1))
        args = (state, R(5, s), R(5, s), rz, R(3, 1), 0.005, 9.81, 10.0, 25.0, (4.0, 16.0), (32.0, 384.0, 2048.0, 4096.0),
                (32.0, 384.0, 2048.0, 4096.0), i % 2 == 0, 30.0, 9.81, i % 3 != 0, 6.0, 9.0, R(3, 1), R(3, 0.5), i % 5 != 0,
                math.tan(math.radians(30)), math.tan(math.radians(25)), 12.0, 12.0, i % 4 != 0, rows, 0.5, 7.0)
        assert fl._control_step(*args) == fl._control_step.py_func(*args)
        fm = (R(5, s), R(5, s), rz, R(3, 1), 9.81)
        assert fl._flat_map(*fm) == fl._flat_map.py_func(*fm)


_RUN = """
import hashlib, sys
import numpy as np
from flatservo_common.world.scenario import load_scenario
from flatservo_sim.simulator import SimConfig, run
log = run(load_scenario("paper-4.2").with_wind(6.0), SimConfig(mode=sys.argv[1], duration=4.0, seed=2))
h = hashlib.sha256()
for k in ("state", "u_cmd", "u_applied", "gen"):
    h.update(np.ascontiguousarray(np.asarray(log.ticks[k], float)).tobytes())
for k in ("u_meas", "v_meas", "area"):
    h.update(np.ascontiguousarray(np.asarray(log.frames[k], float)).tobytes())
print(h.hexdigest())
"""


def test_a_closed_loop_run_compiled_equals_the_same_run_interpreted(tmp_path):
    """4 s of paper-4.2 in gusty wind, each mode: the flight's every state, command and measurement with the kernels
    compiled and with FLATSERVO_JIT=0 (the same functions run by CPython), bit for bit."""
    for mode in ("improved", "paper", "classic"):
        digests = []
        for flag in ("1", "0"):
            env = {**os.environ, "FLATSERVO_JIT": flag}
            r = subprocess.run([sys.executable, "-c", _RUN, mode], env=env, capture_output=True, text=True, timeout=600)
            assert r.returncode == 0, r.stderr[-2000:]
            digests.append(r.stdout.strip())
        assert digests[0] == digests[1], mode
