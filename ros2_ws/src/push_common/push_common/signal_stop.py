"""A threading.Event that signals set, safe however many signals come and whenever.

Python runs a signal handler in the main thread between two of its bytecodes, wherever
that thread is, so a handler must take no lock the main thread may hold. `Event.set()`
takes the Event's lock, and so does `Event.wait()` briefly, so a handler that calls
`stop.set()` can wait forever for a lock its own thread holds: a second signal that comes
while the first handler is inside `set()`, or any signal that comes while the main thread
is entering or leaving `stop.wait()`. The recorder hung like this in a full-suite run at
52fe841: its supervisor was SIGKILLed, at least three signals came, and the recording
process sat in three nested handlers, the innermost waiting for the lock of the outer
`set()`, its file never finished.

Here the handler only writes a byte to a pipe (no lock), and a thread of our own reads it
and sets the Event.
"""
import contextlib
import os
import signal
import threading

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def stop_on_signals(signals=STOP_SIGNALS, restore=True):
    """Yield an Event that any of `signals` sets (the first of them; later ones change
    nothing). Once the block ends the previous handlers are back, or, with
    `restore=False` (a process whose main ends with the block), the signals are ignored:
    a second Ctrl-C during the last prints then changes nothing, as inside the block.
    Main thread only (as `signal.signal`)."""
    stop = threading.Event()
    ending = []
    read_end, write_end = os.pipe()
    os.set_blocking(write_end, False)

    def handler(_number, _frame):
        try:
            os.write(write_end, b'\0')
        except BlockingIOError:     # the pipe is full: bytes are waiting to be read already
            pass

    def relay():
        os.read(read_end, 1)        # until a signal, or the end of the block, writes
        if not ending:
            stop.set()

    thread = threading.Thread(target=relay, name='signal_stop relay', daemon=True)
    thread.start()
    previous = {number: signal.signal(number, handler) for number in signals}
    try:
        yield stop
    finally:
        for number, before in previous.items():
            signal.signal(number, before if restore else signal.SIG_IGN)
        ending.append(True)
        handler(None, None)         # wakes the relay if no signal came
        thread.join()
        os.close(read_end)
        os.close(write_end)
