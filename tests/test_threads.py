"""Native objects used from two threads: a call on an object busy in another thread (a
simulate or run_until, which release the GIL) waits for it instead of deadlocking. Each probe
runs in a subprocess with a timeout, as a deadlock would hang the interpreter itself."""

import subprocess
import sys

import pytest

PROBES = {
    "command": "c.command(0.0, (0, 0, 0, 0))",
    "reset": "c.reset()",
    "simulate": "nh.simulate(c, reference=ref, duration=1.0)",
    "mode": "c.mode",
}

BUSY_CONTROLLER = """
import threading, time
import nonholo as nh
ref = nh.circle((0, 0), radius=1.0, speed=0.5, laps=40)
c = nh.KanayamaTracker(ref)
worker = threading.Thread(target=lambda: nh.simulate(c, reference=ref, period=1e-3))
worker.start()
time.sleep(0.2)
{probe}
worker.join()
print("ok")
"""

BUSY_NAVIGATOR = """
import threading, time
from nonholo import _core
from nonholo.nav import navigate
from nonholo.scenario import default_scenario, tracker_spec
s = default_scenario()
n = _core.Navigator(s.map.grid, start=list(s.start), goal=list(s.goal), robot=s.robot, margin=s.margin,
                    timing=s.timing, tracker=tracker_spec(s), park=None, period=s.period,
                    input_noise=[0.0, 0.0], measurement_noise=[0.0] * 4, seed=0, replan_deviation=0.3,
                    goal_tolerance=[0.05, 0.05], max_time=100.0, obstacles=[])
worker = threading.Thread(target=lambda: n.run_until(100.0))
worker.start()
time.sleep(0.05)
n.status(); n.metrics()
worker.join()
print("ok")
"""


def run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("probe", PROBES.values(), ids=PROBES.keys())
def test_a_controller_busy_in_a_simulation_makes_the_other_thread_wait(probe):
    result = run(BUSY_CONTROLLER.format(probe=probe))
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr


def test_a_navigator_busy_running_makes_the_other_thread_wait():
    result = run(BUSY_NAVIGATOR)
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr


def test_long_native_calls_release_the_gil_so_python_threads_run_beside_them():
    # While a long native call (the lecture's rescaling on a fine clock table) runs in one
    # thread, this thread keeps running: it records the time at each turn of its loop, and one
    # of those times falls in the middle half of the call. Were the GIL held, this thread could
    # not run from the call's start to its end. The verdict asks for progress at all, not for
    # a rate, so that a loaded machine cannot fail it.
    import threading
    import time

    import nonholo as nh

    plan = nh.plan_flat(nh.LECTURE_START, nh.LECTURE_GOAL, nh.LECTURE_TF)
    call: dict[str, float] = {}

    def rescale() -> None:
        call["enter"] = time.perf_counter()
        plan.rescaled(v_max=0.5, omega_max=1.0, grid=2_000_000)
        call["exit"] = time.perf_counter()

    worker = threading.Thread(target=rescale)
    worker.start()
    turns = []
    while worker.is_alive():
        turns.append(time.perf_counter())
    worker.join()
    quarter = 0.25 * (call["exit"] - call["enter"])
    middle = [t for t in turns if call["enter"] + quarter < t < call["exit"] - quarter]
    assert middle, (len(turns), call)
