"""Ctrl-C (SIGINT) stops a plan, a closed loop and a campaign with KeyboardInterrupt, and
the GIL is released while they run."""
import os
import signal
import threading
import time

import pytest

import ocplab


def interrupt_after(seconds):
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def long_step(duration):
    s = ocplab.Scenario.load("step")
    s.update({"horizon.knots": 51, "horizon.dt": 2.0, "simulation.duration": duration})
    return s


def test_a_long_closed_loop_stops_on_sigint(cache):
    s = long_step(3000.0)  # 30000 ticks: several seconds
    ocplab.run(long_step(10.0), plan_cache=cache)  # the plan, cached (same planning problem)
    start = time.monotonic()
    timer = interrupt_after(1.0)
    with pytest.raises(KeyboardInterrupt):
        ocplab.run(s, plan_cache=cache)
    timer.join()
    elapsed = time.monotonic() - start
    assert elapsed < 4.0, elapsed


def test_an_ipopt_plan_stops_on_sigint():
    s = ocplab.Scenario.load("obstacle")  # 1001 knots: seconds of Ipopt
    start = time.monotonic()
    timer = interrupt_after(0.5)
    with pytest.raises(KeyboardInterrupt):
        ocplab.plan(s, backend="ipopt")
    timer.join()
    assert time.monotonic() - start < 3.5
    # Ipopt's lock was released: the next solve works.
    assert ocplab.plan(long_step(100.0), backend="ipopt").ok


def test_a_campaign_stops_and_leaves_no_child(cache):
    s = long_step(3000.0)
    ocplab.run(long_step(10.0), plan_cache=cache)  # the plan is cached before the fork
    start = time.monotonic()
    timer = interrupt_after(1.5)
    with pytest.raises(KeyboardInterrupt):
        ocplab.montecarlo(s, runs=4, jobs=2, plan_cache=cache)
    timer.join()
    assert time.monotonic() - start < 5.0
    with pytest.raises(ChildProcessError):
        os.waitpid(-1, os.WNOHANG)  # every child was reaped


def test_the_gil_is_released_during_a_run(cache):
    s = long_step(300.0)
    ocplab.run(long_step(10.0), plan_cache=cache)
    counter = {"n": 0}
    stop = threading.Event()

    def count():
        while not stop.is_set():
            counter["n"] += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    r = ocplab.run(s, plan_cache=cache)
    stop.set()
    t.join()
    assert r.ok
    # The other thread kept running while the loop flew (about 1 count per ms of it).
    assert counter["n"] > 50
