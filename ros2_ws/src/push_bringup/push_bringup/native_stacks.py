"""Every thread's native (C/C++) stack of a running process, taken with gdb.

A node that does not stop prints its Python stacks on SIGUSR1 (push_common.node_main),
but a hang inside the middleware shows there only as the Python call that entered it
(for instance `Node.destroy_node`). gdb attached for a moment names the C++ frames under
it: which lock or wait the thread is in. gdb is optional: without it (or where the
system does not allow attaching to another process) this says so and returns nothing.
"""
import shutil
import subprocess

#: [s] at most this long for gdb to attach, print and detach (it reads every library's symbols)
GDB_TIMEOUT = 60.0
#: frames printed per thread: enough to reach from the wait up through rmw and rcl into Python
FRAMES_PER_THREAD = 30


def native_stacks(pid, timeout=GDB_TIMEOUT):
    """(stacks or None, why not): the output of gdb's `thread apply all bt` on `pid`."""
    gdb = shutil.which('gdb')
    if gdb is None:
        return None, 'gdb is not installed'
    command = [gdb, '--batch', '--nx', '-p', str(pid),
               '-ex', 'set print thread-events off', '-ex', f'thread apply all bt {FRAMES_PER_THREAD}']
    try:
        done = subprocess.run(command, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, f'gdb did not finish within {timeout:g} s'
    stacks = [line for line in done.stdout.splitlines() if line.startswith(('Thread ', '#'))]
    if not stacks:
        last = (done.stderr.strip().splitlines() or ['no output'])[-1]
        return None, f'gdb could not attach to {pid}: {last}'
    return '\n'.join(stacks), ''
