"""Each slow StampedLatest.wait_for of the timing probe's log against the breakdown
recorder's receive times of that stamp's messages (ms after the wait began).

    python docs/results/experiments/planner_probes/correlate.py TIMING_LOG SOAK_OUT_DIR
"""
import re
import sys

from push_bringup.soak import BREAKDOWN_TOPICS, receive_times_by_stamp

log, out = sys.argv[1], sys.argv[2]
times = receive_times_by_stamp(f'{out}/breakdown.mcap', BREAKDOWN_TOPICS)
for line in open(log):
    match = re.match(r'([\d.]+) StampedLatest.wait_for (\d+) ms \((\d+), (\d+)\)', line)
    if not match:
        continue
    end, duration, stamp = float(match.group(1)), int(match.group(2)), (int(match.group(3)), int(match.group(4)))
    began = end - duration / 1000
    seen = {topic.split('/')[-1]: (round((by_stamp[stamp] / 1e9 - began) * 1000) if stamp in by_stamp else None)
            for topic, by_stamp in times.items()}
    print(f'wait {duration} ms for {stamp}: recorder received {seen}')
