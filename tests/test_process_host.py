"""`ProcessHosted`: an object in a child process, its calls, its errors, its end (and its parent's)."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from hosted_support import Tally

from floatgs.sim.process_host import HostedCallError, ProcessHosted
from floatgs.ui.soak import process_cpu_s


def _gone(pid: int, within_s: float) -> bool:
    end = time.monotonic() + within_s
    while time.monotonic() < end:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def test_calls_run_in_the_child_in_order_and_close_runs_the_objects_close(tmp_path):
    flag = tmp_path / "closed"
    host = ProcessHosted("tally", Tally, str(flag))
    try:
        assert host.call("pid") == host.pid != os.getpid()
        assert host.call("add", 2.0) == 2.0
        host.submit("add", 3.0)
        host.submit("add", 0.5)
        with pytest.raises(HostedCallError, match=r"tally\.pid: the answer to add is still due"):
            host.call("pid")
        assert (host.result(), host.result()) == (5.0, 5.5)  # oldest first
        with pytest.raises(HostedCallError, match="no call is waiting"):
            host.result()
    finally:
        host.close()
    assert not host.alive and flag.read_text() == "closed"


def test_a_method_that_raises_names_itself_and_the_child_goes_on():
    host = ProcessHosted("tally", Tally)
    try:
        host.call("add", 1.0)
        with pytest.raises(HostedCallError, match=r"tally\.divide failed in its process: ZeroDivisionError"):
            host.call("divide", 0.0)
        with pytest.raises(HostedCallError, match=r"tally\.nonesuch failed in its process: AttributeError"):
            host.call("nonesuch")
        assert host.call("divide", 2.0) == 0.5 and host.alive
    finally:
        host.close()


def test_a_failed_construction_and_a_dead_child_say_what_happened():
    with pytest.raises(HostedCallError, match=r"tally\.construction failed in its process: ValueError: Tally: told"):
        ProcessHosted("tally", Tally, None, True)
    host = ProcessHosted("tally", Tally)
    try:
        with pytest.raises(HostedCallError, match=r"tally\.die: its process is gone \(exit code 3\)"):
            host.call("die")
        with pytest.raises(HostedCallError, match=r"tally\.add: its process is gone"):
            host.call("add", 1.0)
        assert not host.alive
    finally:
        host.close()


def test_the_child_ends_when_its_parent_is_killed(tmp_path):
    """A parent killed with SIGKILL runs no clean-up: the child sees its socket close and ends."""
    script = tmp_path / "parent.py"
    script.write_text(textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from hosted_support import Tally
        from floatgs.sim.process_host import ProcessHosted
        host = ProcessHosted("tally", Tally)
        print(host.call("pid"), flush=True)
        time.sleep(60)
    """))
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        child = int(parent.stdout.readline())
        assert not _gone(child, 0.3)  # alive while its parent is
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        assert _gone(child, 10.0), f"the child {child} outlived its killed parent"
    finally:
        parent.kill()


@pytest.fixture
def two_cores(monkeypatch):
    """This process given two cores, as polling needs (on a one-core machine it is turned off)."""
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})


def test_a_polling_child_answers_as_before_and_blocks_once_no_call_comes(two_cores):
    host = ProcessHosted("tally", Tally, spin_s=0.2)
    try:
        assert [host.call("add", 1.0) for _ in range(3)] == [1.0, 2.0, 3.0]
        host.submit("add", 0.5)
        assert host.result() == 3.5
        time.sleep(0.1)  # within its poll: the child keeps its core
        c0 = process_cpu_s(host.pid)
        time.sleep(0.5)  # past it: blocked on the socket, the child takes no CPU
        idle_cpu_s = process_cpu_s(host.pid) - c0
        assert idle_cpu_s < 0.2, f"the child used {idle_cpu_s:.2f} s of CPU in 0.5 s with no call"
        assert host.call("add", 1.0) == 4.5  # and a call after the block is answered
    finally:
        host.close()
    with pytest.raises(ValueError, match=r"tally: spin_s must be a duration ≥ 0 s, got -1"):
        ProcessHosted("tally", Tally, spin_s=-1.0)


def test_a_polling_child_keeps_its_core_between_calls_and_one_that_does_not_poll_leaves_it(two_cores):
    used = {}
    for spin_s in (0.0, 0.5):
        host = ProcessHosted("tally", Tally, spin_s=spin_s)
        try:
            host.call("add", 1.0)
            c0 = process_cpu_s(host.pid)
            time.sleep(0.3)
            used[spin_s] = process_cpu_s(host.pid) - c0
        finally:
            host.close()
    assert used[0.0] < 0.05 and used[0.5] > 0.15, used


def test_a_polling_child_gives_its_core_to_any_process_that_wants_it(monkeypatch):
    """It polls so that its core does not halt, not to keep it: on one core with a busy process, it
    leaves that process nearly all of it."""
    cpu = min(os.sched_getaffinity(0))
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    host = ProcessHosted("tally", Tally, spin_s=10.0)
    busy = "import time\nt = time.monotonic() + 10\nwhile time.monotonic() < t: pass"
    burner = subprocess.Popen([sys.executable, "-c", busy])
    try:
        os.sched_setaffinity(host.pid, {cpu})
        os.sched_setaffinity(burner.pid, {cpu})
        host.call("add", 1.0)  # the child now polls for 10 s
        time.sleep(0.2)
        c0, b0 = process_cpu_s(host.pid), process_cpu_s(burner.pid)
        time.sleep(1.0)
        child_s, burner_s = process_cpu_s(host.pid) - c0, process_cpu_s(burner.pid) - b0
    finally:
        burner.kill()
        burner.wait()
        host.close()
    assert child_s + burner_s > 0.3, (child_s, burner_s)  # the core was shared, and busy
    assert burner_s / (child_s + burner_s) > 0.8, f"the polling child took {child_s:.2f} s of {burner_s:.2f}"


def test_a_process_given_one_core_never_polls(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    host = ProcessHosted("tally", Tally, spin_s=0.5)
    try:
        assert host.spin_s == 0.0 and host.call("add", 1.0) == 1.0
    finally:
        host.close()
