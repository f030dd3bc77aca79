"""During a soak with killed recorders: when the observation of a post-push image is
late (1.5 s), does a FRESH participant's transient-local reader get it at once?"""
import json, sys, time, threading
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from push_common.qos import EVENTS, STATE
from push_msgs.msg import ExecutedPush, ObjectObservation

out = open(sys.argv[1], 'a')
def key(st): return (st.sec, st.nanosec)
rclpy.init()
node = rclpy.create_node('probe')
seen, pending = {}, {}
node.create_subscription(ObjectObservation, '/perception/observation', lambda m: seen.setdefault(key(m.header.stamp), time.time()), STATE)
node.create_subscription(ExecutedPush, '/push/executed', lambda m: pending.setdefault(key(m.header.stamp), time.time()), EVENTS)
done = set()
def fresh_reader(stamp):
    ctx = Context(); rclpy.init(context=ctx)
    n = rclpy.create_node('probe_fresh', context=ctx)
    got = {}
    n.create_subscription(ObjectObservation, '/perception/observation', lambda m: got.setdefault(key(m.header.stamp), time.time()), STATE)
    ex = SingleThreadedExecutor(context=ctx); ex.add_node(n)
    t0 = time.time()
    while time.time() - t0 < 8 and stamp not in got:
        ex.spin_once(timeout_sec=0.05)
    result = dict(fresh_got=stamp in got, fresh_after_s=(got[stamp] - t0) if stamp in got else None,
                  fresh_stamps=len(got))
    n.destroy_node(); rclpy.shutdown(context=ctx)
    return result
while rclpy.ok():
    rclpy.spin_once(node, timeout_sec=0.05)
    now = time.time()
    for stamp, at in list(pending.items()):
        if stamp in seen:
            if stamp in done: pass
            pending.pop(stamp)
            continue
        if now - at > 1.5 and stamp not in done:
            done.add(stamp)
            record = dict(stamp=f'{stamp[0]}.{stamp[1]:09d}', executed_at=at, late_at=now)
            import subprocess; subprocess.run(['/tmp/soak/gdbdump.sh', f'/tmp/soak/gdb_{stamp[0]}_{stamp[1]}'])
            record['gdb_done_at'] = time.time()
            record.update(fresh_reader(stamp))
            # does our own (old) reader get it now?
            t1 = time.time()
            while time.time() - t1 < 3 and stamp not in seen:
                rclpy.spin_once(node, timeout_sec=0.05)
            record['old_reader_got_within_3s_after'] = stamp in seen
            record['old_reader_at'] = seen.get(stamp)
            out.write(json.dumps(record) + '\n'); out.flush()
            print(record, flush=True)
