"""The launcher's stop of a node that does not stop: its stacks in the log, then the
next signal. The node is a stand-in that ignores SIGINT as a hung node would (no DDS)."""
import io
import os
import re
import shutil
import subprocess
import sys
import textwrap

from push_bringup import launcher as launcher_module
from push_bringup.graph import NodeSpec
from ros_helpers import wait_for_file


def stubborn_node(tmp_path, ignored=('SIGINT',)):
    """An executable that ignores the signals `ignored`, dumps its stacks on SIGUSR1 as
    every node does (push_common.node_main), and says it is ready by creating a file."""
    ready = tmp_path / 'ready'
    script = tmp_path / 'stubborn'
    ignores = '; '.join(f'signal.signal(signal.{name}, signal.SIG_IGN)' for name in ignored)
    script.write_text(textwrap.dedent(f"""\
        #!{sys.executable}
        import faulthandler, pathlib, signal, threading
        faulthandler.register(signal.SIGUSR1, all_threads=True)
        {ignores}
        pathlib.Path({str(ready)!r}).touch()
        def hang_here():
            threading.Event().wait()
        hang_here()
        """))
    script.chmod(0o755)
    return script, ready


def started_stubborn(tmp_path, monkeypatch, ignored=('SIGINT',)):
    script, ready = stubborn_node(tmp_path, ignored)
    monkeypatch.setattr(launcher_module, 'find_executable', lambda package, executable: script)
    output = io.StringIO()
    launcher = launcher_module.Launcher([NodeSpec('demo', 'stubborn', 'stubborn')], output=output).start()
    process = launcher.process('stubborn')
    wait_for_file(process, ready, output.getvalue)
    return launcher, output


def test_a_node_that_ignores_sigint_gets_its_stacks_logged_then_sigterm(tmp_path, monkeypatch):
    launcher, output = started_stubborn(tmp_path, monkeypatch)
    codes = launcher.stop(timeout=1.0)
    assert codes == {'stubborn': -15}
    lines = output.getvalue().splitlines()
    said = lines.index('[launcher] stubborn has not stopped 1 s after the last signal: its stacks (SIGUSR1) follow, '
                       'then SIGTERM')
    dump = '\n'.join(lines[said + 1:])
    assert re.search(r'\[stubborn\] (Current thread|Thread) 0x[0-9a-f]+ \(most recent call first\):', dump)
    assert 'in hang_here' in dump, output.getvalue()
    assert 'native stacks' not in output.getvalue()      # only before a SIGKILL


def test_a_node_that_ignores_sigterm_too_gets_its_native_stacks_logged_then_sigkill(tmp_path, monkeypatch):
    launcher, output = started_stubborn(tmp_path, monkeypatch, ignored=('SIGINT', 'SIGTERM'))
    codes = launcher.stop(timeout=1.0)
    assert codes == {'stubborn': -9}
    lines = output.getvalue().splitlines()
    said = lines.index('[launcher] stubborn has not stopped 1 s after the last signal: its stacks (SIGUSR1) follow, '
                       'then SIGKILL')
    after = lines[said + 1:]
    if shutil.which('gdb') is None:
        assert '[launcher] stubborn: no native stacks (gdb is not installed)' in after, output.getvalue()
        return
    native = after.index('[launcher] stubborn: native stacks (gdb):')
    stacks = [line for line in after[native + 1:] if line.startswith('[launcher] ')]
    assert stacks[0].startswith('[launcher] Thread 1 '), output.getvalue()
    # The main thread waits in the C library (threading.Event().wait(): a futex or a semaphore wait).
    assert re.search(r'^\[launcher\] #0 .*(futex|sem_|pthread_cond|clock_nanosleep|__GI)', '\n'.join(stacks), re.M), \
        output.getvalue()


def test_a_program_running_a_launcher_stops_its_nodes_on_sigterm(tmp_path):
    """Python's default SIGTERM ends a process without its `finally`: the soak, killed so,
    left its four nodes running without a parent. A launcher's program exits 143 on
    SIGTERM, and its node has been stopped (SIGINT) by then."""
    ready, stopped = tmp_path / 'ready', tmp_path / 'stopped'
    node = tmp_path / 'polite'
    node.write_text(textwrap.dedent(f"""\
        #!{sys.executable}
        import os, pathlib, signal, threading
        def on_sigint(*_):
            pathlib.Path({str(stopped)!r}).touch()
            os._exit(0)
        signal.signal(signal.SIGINT, on_sigint)
        pathlib.Path({str(ready)!r} + '.part').write_text(str(os.getpid()))
        os.rename({str(ready)!r} + '.part', {str(ready)!r})      # whole, or not there
        threading.Event().wait()
        """))
    node.chmod(0o755)
    program = tmp_path / 'program.py'
    program.write_text(textwrap.dedent(f"""\
        import threading
        from push_bringup import launcher as launcher_module
        from push_bringup.graph import NodeSpec
        launcher_module.find_executable = lambda package, executable: {str(node)!r}
        launcher = launcher_module.Launcher([NodeSpec('demo', 'polite', 'polite')]).start()
        try:
            threading.Event().wait()
        finally:
            launcher.stop(timeout=5.0)
        """))
    process = subprocess.Popen([sys.executable, str(program)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True)
    try:
        wait_for_file(process, ready, process.stdout.read)
        process.terminate()
        assert process.wait(30) == 128 + 15, process.stdout.read()
        assert stopped.exists(), 'the node was not sent SIGINT before the program exited'
    finally:
        if process.poll() is None:
            process.kill()
        if ready.exists() and not stopped.exists():
            os.kill(int(ready.read_text()), 9)     # the orphan the test is about
