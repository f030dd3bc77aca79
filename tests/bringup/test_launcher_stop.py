"""The launcher's stop of a node that does not stop: its stacks in the log, then the
next signal. The node is a stand-in that ignores SIGINT as a hung node would (no DDS)."""
import io
import re
import subprocess
import sys
import textwrap

from push_bringup import launcher as launcher_module
from push_bringup.graph import NodeSpec


def stubborn_node(tmp_path):
    """An executable that ignores SIGINT, dumps its stacks on SIGUSR1 as every node does
    (push_common.node_main), and says it is ready by creating a file."""
    ready = tmp_path / 'ready'
    script = tmp_path / 'stubborn'
    script.write_text(textwrap.dedent(f"""\
        #!{sys.executable}
        import faulthandler, pathlib, signal, threading
        faulthandler.register(signal.SIGUSR1, all_threads=True)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        pathlib.Path({str(ready)!r}).touch()
        def hang_here():
            threading.Event().wait()
        hang_here()
        """))
    script.chmod(0o755)
    return script, ready


def test_a_node_that_ignores_sigint_gets_its_stacks_logged_then_sigterm(tmp_path, monkeypatch):
    script, ready = stubborn_node(tmp_path)
    monkeypatch.setattr(launcher_module, 'find_executable', lambda package, executable: script)
    output = io.StringIO()
    launcher = launcher_module.Launcher([NodeSpec('demo', 'stubborn', 'stubborn')], output=output).start()
    process = launcher.process('stubborn')
    while not ready.exists():
        assert process.poll() is None, output.getvalue()
        try:
            process.wait(0.05)      # it exits, or 50 ms pass, until the file is there
        except subprocess.TimeoutExpired:
            pass
    codes = launcher.stop(timeout=1.0)
    assert codes == {'stubborn': -15}
    lines = output.getvalue().splitlines()
    said = lines.index('[launcher] stubborn has not stopped 1 s after the last signal: its stacks (SIGUSR1) follow, '
                       'then SIGTERM')
    dump = '\n'.join(lines[said + 1:])
    assert re.search(r'\[stubborn\] (Current thread|Thread) 0x[0-9a-f]+ \(most recent call first\):', dump)
    assert 'in hang_here' in dump, output.getvalue()
