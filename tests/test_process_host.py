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
