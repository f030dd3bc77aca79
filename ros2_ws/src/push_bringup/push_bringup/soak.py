"""Soak the node graph: many episodes on one graph, with memory, latency and (optionally)
a recorder that is killed mid-episode.

    python -m push_bringup.soak --episodes 100                 # memory and latency
    python -m push_bringup.soak --episodes 25 --kill-recorder  # recording never disturbs
    python -m push_bringup.soak --episodes 25 --stop-recorder  # nor does a stalled recorder
    python -m push_bringup.soak --episodes 14 --breakdown      # where a push's time goes

Brings the four nodes up once (push_bringup.launcher), then runs episodes through
PushCommander: a reset to a development trial (novel shapes, seeds outside the test
split), a push_to_pose goal with the main job's settings. Prints every episode, and
every `--report-every` episodes the resident memory (VmRSS) of each node process.

Latency per push is the time between consecutive feedback messages of a goal (the
planner sends one per executed push: execute_push sent, the object settled, the
post-push observation and /pcom in, the next decision made), and for the first push
the time from the goal's acceptance to its first feedback. The same trials run
in-process (push_learning.world_environment, no ROS) give the reference: the episode
time of each loop, and the graph's time over the in-process one.

With --kill-recorder a recorder (flush period `--flush-period`) records every topic
and is SIGKILLed at the second push of each episode, then started again; a reference
recorder that is never killed records beside it. The SIGKILL goes to the process the
soak started, the recorder's supervisor (push_bringup.recorder_supervisor), as a user's
`kill -9 PID` would. Once its recording process has ended (at most 20 s), each killed
file is read with the project's BagReader and with mcap's NonSeekingReader: per
episode, the fraction of the reference's messages up to 0.2 s before the kill that the
killed file holds. Episodes that abort are counted.

With --stop-recorder the recorder's recording process (the one that holds its DDS
participant) is stopped with SIGSTOP at the second push instead, as a recorder that
hangs would be, and continued (SIGCONT) and stopped cleanly after the episode: the
episodes that abort while it is stalled are counted.

With `--fault-delay D` either fault comes a random 0 to D seconds after the second
push's feedback (uniform, one draw per episode from `--fault-seed`), not at it: what a
stalled or killed recorder does to the graph can depend on what it was doing then (the
shared-memory stall of docs/results/experiments/fewer_wakes.md came at one phase only).

With --breakdown a recorder records /push/executed, /perception/object_mask,
/perception/observation and /pcom; each push's latency is then split by the recorder's
receive times of the messages of its post-push image (same stamp): from the previous
feedback to /push/executed (the planner's decision, the execute_push round trip, the
push's physics and rendering), to perception's object mask; from the mask, the PPE's
/pcom and the tracker's observation, which run side by side; from the later of those
two to the planner's feedback. The recorder's own work adds to the machine's load.

Results (per-episode records, the summary, the run's provenance) go to `--out` as
soak.json; `--publish docs/results/soak.json [docs/results/soak_kill.json]` writes the
README's table from committed ones (`--check`: a test compares).
"""
import argparse
import json
import math
import os
import signal
import random
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

from push_bringup.bag_reader import BagReader
from push_bringup.commander import PushCommander, pose_goal
from push_bringup.graph import graph_configuration, graph_nodes
from push_bringup.launcher import Launcher
from push_bringup.recorder_supervisor import child_pids, has_exited, wait_for_exit
from push_common.dds_profile import profile_path
from push_msgs.action import PushToPose
from push_sim import shapes

SOAK_SEED = 500          # trials of the soak: development seeds, never the test split's
RECORDED_TOPICS = ['/camera/image_raw', '/perception/object_mask', '/perception/observation', '/pcom',
                   '/push/executed']
BREAKDOWN_TOPICS = ['/push/executed', '/perception/object_mask', '/perception/observation', '/pcom']
BREAKDOWN_PARTS = ('to_executed', 'object_mask', 'ppe', 'tracker', 'planner')
STAGE_CAP_FDE = PushToPose.Feedback.STAGE_CAP_FDE
# (`perception`: the part of the runs before the object mask, when the PPE stepped on the
# full observation: from /push/executed to the observation; `ppe` was from there.)
BREAKDOWN_LABELS = dict(to_executed='decision + execute_push + physics', perception='perception',
                        object_mask='image to object mask', tracker='tracker (beside the PPE)',
                        ppe='PPE', planner='planner to feedback')


def rss_mib(pid):
    """Resident memory of a process [MiB] (Linux /proc)."""
    with open(f'/proc/{pid}/status') as status:
        for line in status:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def percentile(values, q):
    ordered = sorted(values)
    if not ordered:
        return float('nan')
    index = min(len(ordered) - 1, max(0, math.ceil(q / 100.0 * len(ordered)) - 1))
    return ordered[index]


def start_recorder(path, node_name, flush_period, env, topics=None, qos_overrides=None, supervised=True):
    """A recorder process of every topic (or of `topics`), with rosbag2's QoS-override
    file `qos_overrides` if given; `supervised=False` records in that process itself
    (`--no-supervisor`)."""
    selection = list(topics) if topics else ['-a']
    overrides = ['--qos-profile-overrides-path', str(qos_overrides)] if qos_overrides else []
    own = [] if supervised else ['--no-supervisor']
    with open(recorder_log_path(path), 'w') as log:     # the child keeps its own descriptor
        return subprocess.Popen([sys.executable, '-m', 'push_bringup.recorder', *selection, '-o', str(path),
                                 '--node-name', node_name, '--flush-period', str(flush_period), *overrides, *own],
                                stdout=log, stderr=subprocess.STDOUT, env=env)


def recorder_log_path(bag_path):
    """Where start_recorder writes the recorder's output: beside its bag."""
    return Path(bag_path).with_suffix('.log')


def wait_until_subscribed(commander, recorder, bag_path, node_name, topics, timeout=60.0):
    """Wait until the graph shows `node_name` subscribed to every topic of `topics`;
    else fail saying what the graph shows on them and what the recorder printed."""
    if commander.spin_until(lambda: commander.subscribed(node_name, topics), timeout):
        return
    seen = {topic: sorted(info.node_name for info in commander.node.get_subscriptions_info_by_topic(topic))
            for topic in topics}
    state = 'running' if recorder.poll() is None else f'exited with {recorder.returncode}'
    output = recorder_log_path(bag_path).read_text()[-2000:]
    raise RuntimeError(f'{node_name} did not subscribe within {timeout:g} s (its process {state}); '
                       f'subscribers seen: {seen}; its output: {output!r}')


def kill_recorder(recorder):
    """SIGKILL a recorder started by start_recorder, noting its recording process first
    (`recording_pids`: the supervisor's child, which then finalises the file)."""
    recorder.recording_pids = child_pids(recorder.pid)
    recorder.send_signal(signal.SIGKILL)


def participant_pids(recorder):
    """The process of a recorder started by start_recorder that holds its DDS
    participant: the supervisor's child, or the recorder itself without one."""
    return child_pids(recorder.pid) or [recorder.pid]


def stop_recorder(recorder):
    """SIGSTOP a recorder's participant_pids (noted as `recording_pids`)."""
    recorder.recording_pids = participant_pids(recorder)
    for pid in recorder.recording_pids:
        os.kill(pid, signal.SIGSTOP)


def resume_and_end_recorder(recorder, timeout=20):
    """SIGCONT a recorder stopped by stop_recorder, then stop it with SIGINT (its file
    is finalised); whether every process of it has ended within `timeout` seconds."""
    for pid in recorder.recording_pids:
        if not has_exited(pid):
            os.kill(pid, signal.SIGCONT)
    recorder.send_signal(signal.SIGINT)
    try:
        recorder.wait(timeout)
    except subprocess.TimeoutExpired:
        return False
    return wait_for_exit(recorder.recording_pids, timeout)


def log_times(path, topics, streaming=False):
    """Log times [ns] of the messages on `topics` readable in a (possibly truncated) MCAP file."""
    if streaming:
        from mcap.exceptions import EndOfFile
        from mcap.reader import NonSeekingReader
        times = []
        with open(path, 'rb') as stream:
            try:
                for _, channel, message in NonSeekingReader(stream).iter_messages(log_time_order=False):
                    if channel.topic in topics:
                        times.append(message.log_time)
            except EndOfFile:
                pass
        return times
    with BagReader(path) as reader:
        return [message.log_time for _, message in reader.messages(topics=topics)]


def recoverable(killed_path, reference_path, ready_ns, killed_at_ns, margin_s=0.2):
    """(fraction by BagReader, by mcap's stream reader) of the messages on RECORDED_TOPICS
    (those both recorders were seen subscribed to at `ready_ns`) that the reference
    recorder received from then to margin_s before the kill, found in the killed file."""
    cutoff = killed_at_ns - int(margin_s * 1e9)
    wanted = sum(1 for t in log_times(reference_path, RECORDED_TOPICS) if ready_ns <= t <= cutoff)
    if wanted == 0:
        return 1.0, 1.0
    if not Path(killed_path).exists():
        return 0.0, 0.0
    ours = sum(1 for t in log_times(killed_path, RECORDED_TOPICS) if ready_ns <= t <= cutoff)
    mcaps = sum(1 for t in log_times(killed_path, RECORDED_TOPICS, streaming=True) if ready_ns <= t <= cutoff)
    return min(1.0, ours / wanted), min(1.0, mcaps / wanted)


def receive_times_by_stamp(path, topics):
    """{topic: {(sec, nanosec) of the message's header stamp: first log time [ns]}}."""
    from rclpy.serialization import deserialize_message
    from geometry_msgs.msg import PointStamped
    from push_msgs.msg import ExecutedPush, ObjectMask, ObjectObservation
    types = {'/push/executed': ExecutedPush, '/perception/object_mask': ObjectMask,
             '/perception/observation': ObjectObservation, '/pcom': PointStamped}
    times = {topic: {} for topic in topics}
    with BagReader(path) as reader:
        for topic in topics:
            for _, message in reader.messages(topics=[topic]):
                stamp = deserialize_message(message.data, types[topic]).header.stamp
                times[topic].setdefault((stamp.sec, stamp.nanosec), message.log_time)
    return times


def latency_breakdown(records, times):
    """Per push, {part: ms} (BREAKDOWN_PARTS) from the feedback wall times of each
    episode and the recorder's receive times: the push's /push/executed is the last one
    received between the previous feedback and this one."""
    executed = sorted((t, stamp) for stamp, t in times['/push/executed'].items())
    pushes = []
    for record in records:
        walls = record.get('feedback_wall_ns', [])
        for previous, feedback in zip(walls, walls[1:]):
            inside = [(t, stamp) for t, stamp in executed if previous < t < feedback]
            if not inside:
                continue
            t_executed, stamp = inside[-1]
            t_mask = times['/perception/object_mask'].get(stamp)
            t_observation = times['/perception/observation'].get(stamp)
            t_pcom = times['/pcom'].get(stamp)
            if t_mask is None or t_observation is None or t_pcom is None:
                continue
            pushes.append(dict(to_executed=(t_executed - previous) / 1e6, object_mask=(t_mask - t_executed) / 1e6,
                               ppe=(t_pcom - t_mask) / 1e6, tracker=(t_observation - t_mask) / 1e6,
                               planner=(feedback - max(t_pcom, t_observation)) / 1e6))
    return pushes


def in_process_times(trials, samples):
    """Episode wall time [s] of each trial in the in-process loop (no ROS)."""
    from push_planner.episode import Goal
    from push_learning.evaluation.closed_loop import run_trial
    from push_planner.models.bundle import load_bundle
    from push_planner.planner import TwoStagePlanner
    from push_learning.world_environment import WorldEnvironment
    from push_sim.world import PushWorld
    world = PushWorld()
    bundle = load_bundle()
    environment = WorldEnvironment(world, bundle)
    planner = TwoStagePlanner(bundle, environment.perceiver.camera)
    times = []
    for trial, seed in trials:
        started = time.perf_counter()
        run_trial(world, environment, planner, trial, Goal(num_samples=samples, max_steps=20), seed)
        times.append(time.perf_counter() - started)
    world.close()
    return times


def run(args, argv):
    from push_planner.episode import Mode
    from push_learning.evaluation.provenance import run_record
    from push_learning.evaluation.trials import make_trial
    provenance = run_record('push_bringup.soak', argv, 1)   # code version, weights hashes, machine
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    killed_env = dict(item.split('=', 1) for item in args.killed_env)
    log = open(out / 'graph.log', 'w')
    nodes = graph_nodes(sim_parameters={'publish_rate': 1.0})
    configuration = graph_configuration(nodes)
    launcher = Launcher(nodes, output=log, env=env).start()
    commander = PushCommander('soak')
    reference = killed = breakdown_recorder = None
    records, memory = [], []
    novel = sorted(shapes.NOVEL_SHAPES)
    trials = [(make_trial(novel[k % len(novel)], k // len(novel), Mode.FULL, seed=SOAK_SEED), SOAK_SEED + k)
              for k in range(args.episodes)]
    try:
        commander.wait_until_ready(120)
        pids = {spec.name: process.pid for spec, process in launcher.processes}
        if args.kill_recorder:
            reference = start_recorder(out / 'reference.mcap', 'soak_reference_recorder', args.flush_period, env)
        if args.breakdown:
            # The breakdown's recorder takes the messages as the nodes do, by shared memory
            # (the graph's profile; a recorder reads over UDP by default, push_common.dds_profile):
            # over UDP they reach it later than the nodes, which would shift every part. It is
            # never stopped or killed.
            breakdown_recorder = start_recorder(out / 'breakdown.mcap', 'soak_breakdown_recorder', args.flush_period,
                                                {**env, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile_path())},
                                                BREAKDOWN_TOPICS)
            wait_until_subscribed(commander, breakdown_recorder, out / 'breakdown.mcap', 'soak_breakdown_recorder',
                                  BREAKDOWN_TOPICS)
        fault_delays = random.Random(args.fault_seed)
        for k, (trial, seed) in enumerate(trials):
            killed_path, killed_at, faulted_feedback_ns, fault_timer = None, None, None, None
            # Drawn for every episode, so that a trial's delay does not depend on the others'.
            fault_delay = fault_delays.uniform(0.0, args.fault_delay)
            if args.kill_recorder or args.stop_recorder:
                fault = 'killed' if args.kill_recorder else 'stopped'
                killed_path = out / f'{fault}_{k:03d}.mcap'
                # A name of its own: a killed recorder stays in the graph until its lease ends.
                name = f'soak_{fault}_recorder_{k}'
                killed = start_recorder(killed_path, name, args.flush_period, {**env, **killed_env},
                                        qos_overrides=args.killed_qos, supervised=not args.killed_unsupervised)
                if args.kill_recorder:
                    wait_until_subscribed(commander, reference, out / 'reference.mcap', 'soak_reference_recorder',
                                          RECORDED_TOPICS)
                wait_until_subscribed(commander, killed, killed_path, name, RECORDED_TOPICS)
                killed_ready = time.time_ns()
            response = commander.reset(shape=trial.shape, x=trial.pose[0], y=trial.pose[1], yaw=trial.pose[2],
                                       pcom_x=trial.pcom_offset[0], pcom_y=trial.pcom_offset[1])
            if not response.success:
                raise RuntimeError(response.message)
            stamps, walls, stages = [], [], []

            def fault():
                nonlocal killed_at
                (kill_recorder if args.kill_recorder else stop_recorder)(killed)
                killed_at = time.time_ns()

            def on_feedback(feedback):
                nonlocal faulted_feedback_ns, fault_timer
                stamps.append(time.perf_counter())
                walls.append(time.time_ns())
                stages.append(int(feedback.stage))
                if killed is not None and len(stamps) == 2 and faulted_feedback_ns is None:
                    faulted_feedback_ns = walls[-1]
                    if fault_delay > 0:    # a timer: the commander's thread goes on taking messages
                        fault_timer = threading.Timer(fault_delay, fault)
                        fault_timer.start()
                    else:
                        fault()

            started = time.perf_counter()
            handle = commander.send_goal(pose_goal(trial.target_xy, rotation=math.pi, num_samples=args.samples,
                                                   seed=seed), feedback=on_feedback)
            accepted, accepted_wall = time.perf_counter(), time.time_ns()
            result = commander.wait_for_result(handle, timeout=600)
            ended = time.perf_counter()
            if fault_timer is not None:
                fault_timer.join()     # a fault due after the episode's end still comes
            latencies = [b - a for a, b in zip([accepted] + stamps[:-1], stamps)]
            record = dict(episode=k, shape=trial.shape, seed=seed, success=bool(result.success),
                          aborted=result.message.startswith(('aborted', 'goal rejected')), message=result.message,
                          pushes=int(result.stage1_steps + result.stage2_steps), seconds=ended - started,
                          push_latencies_s=latencies, push_stages=stages[:len(latencies)])
            if args.breakdown:
                record['feedback_wall_ns'] = [accepted_wall] + walls
            if killed is not None and faulted_feedback_ns is not None:
                record.update(fault_delay_s=fault_delay, fault_after_feedback_s=(killed_at - faulted_feedback_ns) / 1e9)
            if killed is not None and args.stop_recorder:
                stopped = killed_at is not None     # else the episode ended before its second push
                if not stopped:
                    killed.recording_pids = participant_pids(killed)
                finished = resume_and_end_recorder(killed)
                killed = None
                record.update(recorder_stopped=stopped, stopped_at_ns=killed_at, recording_finished=finished)
            if killed is not None:
                if killed_at is None:       # ended before its second push
                    kill_recorder(killed)
                    killed_at = time.time_ns()
                killed.wait(10)
                # What the file holds once the recording process has finished with it.
                finished = wait_for_exit(killed.recording_pids, 20)
                killed = None
                ours, theirs = recoverable(killed_path, out / 'reference.mcap', killed_ready, killed_at)
                record.update(recoverable_bag_reader=ours, recoverable_mcap_stream=theirs,
                              killed_ready_ns=killed_ready, killed_at_ns=killed_at, recording_finished=finished)
            records.append(record)
            print(f'[soak] episode {k + 1:3d}/{len(trials)} {trial.shape}: '
                  f'{"success" if result.success else "failure"} in {record["pushes"]} pushes, '
                  f'{record["seconds"]:.1f} s; {result.message}'
                  + (f'; recoverable {record["recoverable_bag_reader"]:.1%}' if 'recoverable_bag_reader' in record
                     else ''), flush=True)
            if (k + 1) % args.report_every == 0 or k + 1 == len(trials):
                sample = {name: rss_mib(pid) for name, pid in pids.items()}
                memory.append(dict(episodes=k + 1, rss_mib=sample))
                print('[soak] RSS after %d episodes: %s' % (
                    k + 1, ', '.join(f'{name} {mib:.1f} MiB' for name, mib in sample.items())), flush=True)
    finally:
        for recorder in (killed, reference, breakdown_recorder):
            for pid in getattr(recorder, 'recording_pids', []):    # a stopped one must run to stop
                if not has_exited(pid):
                    os.kill(pid, signal.SIGCONT)
            if recorder is not None and recorder.poll() is None:
                recorder.send_signal(signal.SIGINT)
                recorder.wait(20)
        commander.close()
        launcher.stop()
        log.close()
    summary = summarise(records, memory)
    if args.breakdown:
        parts = latency_breakdown(records, receive_times_by_stamp(out / 'breakdown.mcap', BREAKDOWN_TOPICS))
        summary['latency_breakdown_ms'] = {
            part: dict(p50=percentile([p[part] for p in parts], 50), p90=percentile([p[part] for p in parts], 90))
            for part in BREAKDOWN_PARTS}
        summary['latency_breakdown_pushes'] = len(parts)
    summary['load_average_1min_end'] = os.getloadavg()[0]   # what else ran on the machine
    if args.in_process:
        reference_times = in_process_times(trials, args.samples)
        summary['in_process_episode_s_median'] = statistics.median(reference_times)
        summary['graph_over_in_process_median'] = statistics.median(
            r['seconds'] / t for r, t in zip(records, reference_times))
    (out / 'soak.json').write_text(json.dumps(dict(provenance=provenance, arguments=vars(args),
                                                   configuration=configuration, summary=summary,
                                                   memory=memory, episodes=records), indent=1) + '\n')
    print_summary(summary)
    print(f'[soak] results: {out / "soak.json"}')
    return 0


def first_stage2_paired(records, resamples=2000, seed=0):
    """The first stage-2 push of each episode against that episode's later stage-2 pushes:
    per episode with both, the first one's latency minus the median of the later ones;
    their median over the episodes and a 95% bootstrap interval of it (seeded), in ms;
    None without such episodes. Paired within the episode, so that the episodes with many
    stage-2 pushes (the pooled medians' weights) and the machine's minute-to-minute speed
    cancel: "the first no slower" is a claim about the same goal's pushes."""
    differences = []
    for record in records:
        stage2 = [x for x, stage in zip(record['push_latencies_s'], record.get('push_stages', []))
                  if stage == STAGE_CAP_FDE]
        if len(stage2) >= 2:
            differences.append((stage2[0] - statistics.median(stage2[1:])) * 1e3)
    if not differences:
        return None
    draw = random.Random(seed)
    medians = sorted(statistics.median(draw.choices(differences, k=len(differences))) for _ in range(resamples))
    return dict(median_ms=statistics.median(differences), ci95_ms=[medians[int(0.025 * resamples)],
                                                                    medians[int(0.975 * resamples) - 1]],
                episodes=len(differences))


def summarise(records, memory):
    latencies = [x for r in records for x in r['push_latencies_s']]
    firsts = [r['push_latencies_s'][0] for r in records if r['push_latencies_s']]
    rest = [x for r in records for x in r['push_latencies_s'][1:]]
    summary = dict(episodes=len(records), successes=sum(r['success'] for r in records),
                   aborted=sum(r['aborted'] for r in records),
                   latency_s=dict(p50=percentile(latencies, 50), p90=percentile(latencies, 90),
                                  p99=percentile(latencies, 99), max=max(latencies, default=float('nan'))),
                   first_push_latency_s_median=percentile(firsts, 50),
                   other_push_latency_s_median=percentile(rest, 50),
                   episode_s_median=statistics.median(r['seconds'] for r in records) if records else float('nan'))
    # The first stage-2 push of each episode (CAP and FDE's first call of the goal) against
    # the episode's later stage-2 pushes.
    stage2 = [[x for x, stage in zip(r['push_latencies_s'], r.get('push_stages', [])) if stage == STAGE_CAP_FDE]
              for r in records]
    if any(stage2):
        summary['first_stage2_latency_s_median'] = percentile([s[0] for s in stage2 if s], 50)
        summary['other_stage2_latency_s_median'] = percentile([x for s in stage2 for x in s[1:]], 50)
    paired = first_stage2_paired(records)
    if paired is not None:
        summary['first_stage2_minus_later'] = paired
    if len(memory) >= 2:
        first = next((m for m in memory if m['episodes'] >= 10), memory[0])
        summary['rss_growth_mib_after_first_10'] = {name: memory[-1]['rss_mib'][name] - first['rss_mib'][name]
                                                    for name in memory[-1]['rss_mib']}
    stops = [r for r in records if r.get('recorder_stopped')]
    if any('recorder_stopped' in r for r in records):
        summary['recorder_stops'] = len(stops)
        summary['aborted_with_stop'] = sum(r['aborted'] for r in stops)
        summary['stalled_with_stop'] = sum(waited_out(r) for r in stops)
    kills = [r for r in records if 'recoverable_bag_reader' in r]
    if kills:
        summary['recorder_kills'] = len(kills)
        summary['aborted_with_kill'] = sum(r['aborted'] for r in kills)
        summary['stalled_with_kill'] = sum(waited_out(r) for r in kills)
        for key in ('recoverable_bag_reader', 'recoverable_mcap_stream'):
            values = [r[key] for r in kills]
            summary[key] = dict(median=statistics.median(values), min=min(values))
    return summary


def print_summary(summary):
    latency = summary['latency_s']
    print(f"[soak] {summary['successes']}/{summary['episodes']} episodes reached the goal, {summary['aborted']} aborted")
    print(f"[soak] per-push latency (feedback to feedback): p50 {latency['p50'] * 1e3:.0f} ms, "
          f"p90 {latency['p90'] * 1e3:.0f} ms, p99 {latency['p99'] * 1e3:.0f} ms, max {latency['max'] * 1e3:.0f} ms; "
          f"first push {summary['first_push_latency_s_median'] * 1e3:.0f} ms, "
          f"others {summary['other_push_latency_s_median'] * 1e3:.0f} ms (medians)")
    if 'first_stage2_latency_s_median' in summary:
        print(f"[soak] first stage-2 push {summary['first_stage2_latency_s_median'] * 1e3:.0f} ms, the later ones "
              f"{summary['other_stage2_latency_s_median'] * 1e3:.0f} ms (medians)")
    if 'first_stage2_minus_later' in summary:
        paired = summary['first_stage2_minus_later']
        print(f"[soak] first stage-2 push minus the same episode's later ones: median {paired['median_ms']:+.1f} ms "
              f"(95% interval {paired['ci95_ms'][0]:+.1f} to {paired['ci95_ms'][1]:+.1f}, {paired['episodes']} episodes)")
    if 'graph_over_in_process_median' in summary:
        print(f"[soak] episode time: graph {summary['episode_s_median']:.2f} s, in-process "
              f"{summary['in_process_episode_s_median']:.2f} s (median ratio {summary['graph_over_in_process_median']:.2f})")
    if 'rss_growth_mib_after_first_10' in summary:
        print('[soak] RSS growth after the first 10 episodes: ' + ', '.join(
            f'{name} {mib:+.1f} MiB' for name, mib in summary['rss_growth_mib_after_first_10'].items()))
    if 'latency_breakdown_ms' in summary:
        parts = summary['latency_breakdown_ms']
        print(f"[soak] where a push's time goes ({summary['latency_breakdown_pushes']} pushes, p50 / p90): "
              + ', '.join(f"{BREAKDOWN_LABELS[part]} {parts[part]['p50']:.0f} / {parts[part]['p90']:.0f} ms"
                          for part in parts))
    if 'recorder_stops' in summary:
        print(f"[soak] recorder stopped (SIGSTOP) mid-episode in {summary['recorder_stops']} episodes: "
              f"{summary['aborted_with_stop']} aborted ({summary['stalled_with_stop']} waiting out a message)")
    if 'recorder_kills' in summary:
        print(f"[soak] recorder SIGKILLed in {summary['recorder_kills']} episodes: {summary['aborted_with_kill']} "
              f"aborted ({summary['stalled_with_kill']} waiting out a message); messages up to 0.2 s before the kill readable: BagReader median "
              f"{summary['recoverable_bag_reader']['median']:.1%} (worst {summary['recoverable_bag_reader']['min']:.1%}), "
              f"mcap stream reader median {summary['recoverable_mcap_stream']['median']:.1%} "
              f"(worst {summary['recoverable_mcap_stream']['min']:.1%})")


README_BEGIN, README_END = '<!-- graph-soak:begin -->', '<!-- graph-soak:end -->'
# The goals of the graph's latency and memory budget (issue: the graph under faults and load).
GOALS = dict(p50_ms=40, p99_ms=150, stall_ms=300, growth_mib=5.0, ratio=2.0)


def waited_out(record):
    """Whether an episode ended for want of a message (an observation, a /pcom, a reply):
    the planner's and the commander's timeouts all say 'no ... within' or 'no good
    observation'; the other aborts (the object fell off, a rejected push) are the
    episode's own."""
    return record['aborted'] and record['message'].startswith(('aborted: no ', 'goal rejected: no '))


def readme_lines(document):
    """The README's soak paragraph and table, from a soak.json."""
    summary, provenance = document['summary'], document['provenance']
    latency = summary['latency_s']
    machine = provenance['machine']
    load = summary.get('load_average_1min_end')
    lines = [f"`{provenance['command']}` on {machine['cpu_model']} ({machine['cores']} cores"
             + (f", load average {load:.1f} at the end" if load is not None else '') + "), code "
             f"`{provenance['code']['version']}`: {summary['successes']} of {summary['episodes']} episodes reached "
             f"the goal, {summary['aborted']} aborted.", '',
             '| measure | measured | goal |', '| --- | --- | --- |',
             f"| per-push latency p50 / p90 / p99 | {latency['p50'] * 1e3:.0f} / {latency['p90'] * 1e3:.0f} / "
             f"{latency['p99'] * 1e3:.0f} ms | p50 <= {GOALS['p50_ms']} ms, p99 <= {GOALS['p99_ms']} ms |",
             f"| longest push (stall) | {latency['max'] * 1e3:.0f} ms | <= {GOALS['stall_ms']} ms |",
             f"| first push / the others (medians) | {summary['first_push_latency_s_median'] * 1e3:.0f} / "
             f"{summary['other_push_latency_s_median'] * 1e3:.0f} ms | - (the goal's setup counts in the first) |"]
    if 'first_stage2_latency_s_median' in summary:
        lines.append(f"| first stage-2 push / the later ones (medians) | "
                     f"{summary['first_stage2_latency_s_median'] * 1e3:.0f} / "
                     f"{summary['other_stage2_latency_s_median'] * 1e3:.0f} ms | first no slower |")
    # Computed from the episode records here too, so that files written before the
    # summary had it say it as well.
    paired = summary.get('first_stage2_minus_later') or first_stage2_paired(document['episodes'])
    if paired is not None:
        lines.append(f"| first stage-2 push minus the same episode's later ones (median over "
                     f"{paired['episodes']} episodes, 95% interval) | {paired['median_ms']:+.1f} ms "
                     f"({paired['ci95_ms'][0]:+.1f} to {paired['ci95_ms'][1]:+.1f}) | first no slower: <= 0, or 0 inside the interval |")
    if 'graph_over_in_process_median' in summary:
        lines.append(f"| episode time, graph / in-process (median ratio) | {summary['episode_s_median']:.2f} / "
                     f"{summary['in_process_episode_s_median']:.2f} s ({summary['graph_over_in_process_median']:.2f}x) "
                     f"| <= {GOALS['ratio']:g}x |")
    for name, mib in summary.get('rss_growth_mib_after_first_10', {}).items():
        lines.append(f"| RSS growth of `{name}` after the first 10 episodes | {mib:+.1f} MiB "
                     f"(at the end {document['memory'][-1]['rss_mib'][name]:.0f} MiB) | <= {GOALS['growth_mib']:g} MiB |")
    if 'latency_breakdown_ms' in summary:
        parts = summary['latency_breakdown_ms']
        lines.append("| where a push's time goes, p50 (p90) | " + ', '.join(
            f"{BREAKDOWN_LABELS[part]} {parts[part]['p50']:.0f} ({parts[part]['p90']:.0f}) ms" for part in parts)
            + ' | - |')
    if 'recorder_stops' in summary:
        lines.append(f"| episodes aborted while the recorder was stopped with SIGSTOP (of them waiting out a message) | "
                     f"{summary['aborted_with_stop']} of {summary['recorder_stops']} "
                     f"({summary['stalled_with_stop']}) | 0 |")
    if 'recorder_kills' in summary:
        lines.append(f"| episodes aborted when the recorder was SIGKILLed (of them waiting out a message) | "
                     f"{summary['aborted_with_kill']} of {summary['recorder_kills']} "
                     f"({summary['stalled_with_kill']}) | 0 |")
        lines.append(f"| messages up to 0.2 s before a kill readable (worst) | "
                     f"{summary['recoverable_bag_reader']['min']:.1%} (BagReader), "
                     f"{summary['recoverable_mcap_stream']['min']:.1%} (mcap stream reader) | >= 99% |")
    return lines + ['']


def publish(results, readme, check=False):
    """Write (or with check, compare) the README's soak block from the result files
    `results` (soak.json, and soak_kill.json if there is one); returns 0 if up to date."""
    documents = [json.loads(Path(path).read_text()) for path in results]
    block = '\n'.join([README_BEGIN, '<!-- generated by `python -m push_bringup.soak --publish ...` from '
                       'docs/results; do not edit -->', '', *(line for d in documents for line in readme_lines(d)),
                       README_END])
    from push_learning.evaluation.publish import publish_block
    return publish_block(readme, block, README_BEGIN, README_END, 'soak results', check)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='soak', description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--episodes', type=int, default=100, help='episodes on one graph')
    parser.add_argument('--report-every', type=int, default=10, help='print RSS per node every this many episodes')
    parser.add_argument('--samples', type=int, default=50, help='CAP samples per stage-2 step')
    parser.add_argument('--kill-recorder', action='store_true', help='SIGKILL a recorder at the 2nd push of each episode')
    parser.add_argument('--stop-recorder', action='store_true',
                        help="SIGSTOP a recorder's recording process at the 2nd push of each episode, SIGCONT it "
                             'after the episode')
    parser.add_argument('--fault-delay', type=float, default=0.0, metavar='SECONDS',
                        help='with --kill-recorder or --stop-recorder: the fault comes a random 0 to SECONDS after the '
                             "2nd push's feedback (uniform, seeded by --fault-seed) instead of at it")
    parser.add_argument('--fault-seed', type=int, default=0, help='seed of the --fault-delay draws')
    parser.add_argument('--flush-period', type=float, default=0.1, help='[s] flush period of the soak recorders')
    parser.add_argument('--killed-env', nargs='+', default=[], metavar='NAME=VALUE',
                        help='with --kill-recorder or --stop-recorder: environment of the killed recorders only (e.g. '
                             'FASTDDS_BUILTIN_TRANSPORTS=UDPv4, FASTRTPS_DEFAULT_PROFILES_FILE=...)')
    parser.add_argument('--killed-qos', default=None, metavar='FILE',
                        help='with --kill-recorder or --stop-recorder: a QoS-override file (--qos-profile-overrides-path) for the '
                             'killed recorders')
    parser.add_argument('--killed-unsupervised', action='store_true',
                        help='with --kill-recorder or --stop-recorder: the recorders record in the killed (or '
                             'stopped) process itself (--no-supervisor), as before the supervisor: a killed one\'s '
                             'participant vanishes')
    parser.add_argument('--in-process', action='store_true', help='also run the same trials in-process, for the ratio')
    parser.add_argument('--breakdown', action='store_true',
                        help="record the graph's messages and split each push's latency by stage")
    parser.add_argument('--out', default=f'runs/soak-{time.strftime("%Y%m%d-%H%M%S")}', help='output folder')
    parser.add_argument('--publish', nargs='+', metavar='SOAK_JSON', default=None,
                        help='run nothing: write the README\'s soak block from these result files')
    parser.add_argument('--check', action='store_true', help='with --publish: exit 1 if the README is out of date')
    parser.add_argument('--readme', default='README.md', help='with --publish: the README to write')
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    if args.publish:
        return publish(args.publish, args.readme, args.check)
    if args.episodes < 1 or args.report_every < 1:
        parser.error('--episodes and --report-every must be >= 1')
    bad = [item for item in args.killed_env if '=' not in item or not item.split('=', 1)[0]]
    if bad:
        parser.error(f'--killed-env: expected NAME=VALUE, got {bad}')
    if not (math.isfinite(args.fault_delay) and args.fault_delay >= 0):
        parser.error(f'--fault-delay: expected a finite number of seconds >= 0, got {args.fault_delay}')
    killed_options = [name for name, value in (('--killed-env', args.killed_env), ('--killed-qos', args.killed_qos),
                                               ('--killed-unsupervised', args.killed_unsupervised),
                                               ('--fault-delay', args.fault_delay)) if value]
    if args.kill_recorder and args.stop_recorder:
        parser.error('--kill-recorder and --stop-recorder: one at a time')
    if killed_options and not (args.kill_recorder or args.stop_recorder):
        parser.error(f'{", ".join(killed_options)}: only with --kill-recorder or --stop-recorder')
    return run(args, argv)


if __name__ == '__main__':
    sys.exit(main())
