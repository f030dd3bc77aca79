"""A NodeSpec's env reaches its node's process only, over the launcher's environment
(as launch_ros Node's additional_env does)."""
import io
import sys
import textwrap

from push_bringup import launcher as launcher_module
from push_bringup.graph import NodeSpec


def test_a_node_gets_its_own_variables_and_the_others_do_not(tmp_path, monkeypatch):
    script = tmp_path / 'print_environment'
    script.write_text(textwrap.dedent(f"""\
        #!{sys.executable}
        import os, pathlib, sys
        name = sys.argv[sys.argv.index('-r') + 1].split(':=')[1]
        pathlib.Path({str(tmp_path)!r}, name).write_text(
            os.environ.get('PUSH_TEST_MARK', 'unset') + ' ' + os.environ['PUSH_TEST_SHARED'])
        """))
    script.chmod(0o755)
    monkeypatch.setattr(launcher_module, 'find_executable', lambda package, executable: script)
    monkeypatch.setenv('PUSH_TEST_SHARED', 'shared')
    nodes = [NodeSpec('demo', 'plain', 'plain'), NodeSpec('demo', 'marked', 'marked', env={'PUSH_TEST_MARK': 'a'})]
    launcher = launcher_module.Launcher(nodes, output=io.StringIO()).start()
    assert [process.wait(30) for _, process in launcher.processes] == [0, 0]
    launcher.stop()
    assert (tmp_path / 'plain').read_text() == 'unset shared'
    assert (tmp_path / 'marked').read_text() == 'a shared'
