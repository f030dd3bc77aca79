"""The soak command, small: two episodes on one graph, a recorder SIGKILLed in each, and
the latency split by stage."""
import json
import subprocess
import sys


def test_soak_reports_memory_latency_and_what_a_killed_recorder_kept(tmp_path):
    out = tmp_path / 'soak'
    run = subprocess.run([sys.executable, '-m', 'push_bringup.soak', '--episodes', '2', '--report-every', '1',
                          '--kill-recorder', '--breakdown', '--out', str(out)], capture_output=True, text=True,
                         timeout=400)
    assert run.returncode == 0, run.stdout + run.stderr
    assert '[soak] RSS after 2 episodes: sim ' in run.stdout and 'per-push latency' in run.stdout, run.stdout
    result = json.loads((out / 'soak.json').read_text())
    summary = result['summary']
    assert summary['episodes'] == 2 and summary['recorder_kills'] == 2
    assert [m['episodes'] for m in result['memory']] == [1, 2]
    assert set(result['memory'][-1]['rss_mib']) == {'sim', 'perception', 'ppe', 'planner'}
    # One feedback per push; the last may come after the result (another DDS entity).
    assert all(e['pushes'] - 1 <= len(e['push_latencies_s']) <= e['pushes'] for e in result['episodes']), result
    # The killed files are read alike by the project's reader and mcap's stream reader
    # (the >= 99 % figure is the soak's to report: a loaded machine delays the flushes).
    for episode in result['episodes']:
        assert 0.0 <= episode['recoverable_bag_reader'] == episode['recoverable_mcap_stream'] <= 1.0, episode
        # The SIGKILL hit the supervisor: its recording process finished the file and ended.
        assert episode['recording_finished'] and episode['killed_at_ns'] > episode['killed_ready_ns'], episode
    # Each push's stage is kept, for the first stage-2 push against the later ones.
    assert all(len(e['push_stages']) == len(e['push_latencies_s']) and set(e['push_stages']) <= {1, 2}
               for e in result['episodes']), result
    if any(2 in e['push_stages'] for e in result['episodes']):
        assert summary['first_stage2_latency_s_median'] > 0, summary
    # Each stage comes after the one before it: the medians are positive.
    assert summary['latency_breakdown_pushes'] >= 2, summary
    assert all(part['p50'] > 0 for part in summary['latency_breakdown_ms'].values()), summary
    assert "where a push's time goes" in run.stdout, run.stdout


def test_the_breakdown_takes_the_last_executed_push_before_each_feedback_and_its_stamp():
    from push_bringup.soak import latency_breakdown
    ms = 1_000_000
    times = {'/push/executed': {(1, 0): 10 * ms, (2, 0): 110 * ms, (3, 0): 190 * ms},
             '/perception/object_mask': {(1, 0): 14 * ms, (2, 0): 113 * ms, (3, 0): 193 * ms},
             '/perception/observation': {(1, 0): 30 * ms, (2, 0): 125 * ms, (3, 0): 200 * ms},
             '/pcom': {(1, 0): 40 * ms, (2, 0): 121 * ms}}
    # Feedback at 50 ms (push 1), at 150 ms (push 2); push 3 has no /pcom: left out. The
    # PPE and the tracker run side by side from the mask; the planner goes on from the
    # later of the two (push 1: the /pcom, push 2: the observation).
    records = [dict(feedback_wall_ns=[0, 50 * ms, 150 * ms, 250 * ms])]
    assert latency_breakdown(records, times) == [
        dict(to_executed=10.0, object_mask=4.0, ppe=26.0, tracker=16.0, planner=10.0),
        dict(to_executed=60.0, object_mask=3.0, ppe=8.0, tracker=12.0, planner=25.0)]


def test_the_first_stage2_push_is_compared_with_its_own_episodes_later_ones():
    from push_bringup.soak import first_stage2_paired
    # Stage 1 pushes (1) do not count; an episode with a single stage-2 push has no pair.
    records = [dict(push_latencies_s=[0.09, 0.050, 0.040, 0.044], push_stages=[1, 2, 2, 2]),   # +8 ms
               dict(push_latencies_s=[0.030, 0.032, 0.034], push_stages=[2, 2, 2]),           # -3 ms
               dict(push_latencies_s=[0.020, 0.080], push_stages=[1, 2]),
               dict(push_latencies_s=[0.041, 0.040], push_stages=[2, 2])]                     # +1 ms
    paired = first_stage2_paired(records)
    assert paired['episodes'] == 3 and abs(paired['median_ms'] - 1.0) < 1e-9, paired
    low, high = paired['ci95_ms']
    assert -3.0 - 1e-9 <= low <= paired['median_ms'] <= high <= 8.0 + 1e-9, paired
    assert first_stage2_paired(records) == paired            # seeded
    assert first_stage2_paired(records[2:3]) is None


def test_the_readme_soak_block_is_generated_from_the_committed_results():
    from pathlib import Path
    from push_bringup import soak
    repo = Path(__file__).resolve().parents[2]
    results = sorted(str(p) for p in (repo / 'docs' / 'results').glob('soak*.json'))
    assert results, 'docs/results/soak.json is the README\'s source'
    assert soak.publish(results, repo / 'README.md', check=True) == 0, \
        'README out of date: python -m push_bringup.soak --publish ' + ' '.join(results)


def test_the_killed_recorder_options_need_kill_recorder(capsys):
    import pytest
    from push_bringup import soak
    with pytest.raises(SystemExit) as stop:
        soak.main(['--episodes', '1', '--killed-unsupervised'])
    assert stop.value.code == 2
    assert '--killed-unsupervised: only with --kill-recorder' in capsys.readouterr().err


def test_an_abort_for_want_of_a_message_is_told_from_the_episodes_own():
    from push_bringup.soak import waited_out
    assert waited_out(dict(aborted=True, message='aborted: no observation of the image 1.2 after the push within 10 s '
                                                 '(is perception running?)'))
    assert waited_out(dict(aborted=True, message='goal rejected: no good observation of the object to start from'))
    assert not waited_out(dict(aborted=True, message='aborted: the object fell off the table'))
    assert not waited_out(dict(aborted=False, message='reached the goal in 4 + 12 pushes'))


def test_soak_stops_a_recorder_mid_episode_and_continues_it_after(tmp_path):
    from push_bringup.bag_reader import BagReader
    out = tmp_path / 'soak'
    run = subprocess.run([sys.executable, '-m', 'push_bringup.soak', '--episodes', '2', '--report-every', '2',
                          '--stop-recorder', '--fault-delay', '0.04', '--out', str(out)],
                         capture_output=True, text=True, timeout=400)
    assert run.returncode == 0, run.stdout + run.stderr
    result = json.loads((out / 'soak.json').read_text())
    summary = result['summary']
    # The first trial takes more than two pushes on a graph nothing has disturbed yet: the
    # stop falls inside it. A stalled recorder can hold up the graph (README), so the
    # second episode may end before its second push; how many episodes it delays or
    # aborts is the soak's to report.
    first = result['episodes'][0]
    assert first['recorder_stopped'] and summary['recorder_stops'] >= 1, result
    # --fault-delay: the stop came its drawn delay (0-40 ms) after the second feedback.
    assert 0 <= first['fault_delay_s'] <= 0.04 and first['fault_after_feedback_s'] >= first['fault_delay_s'], first
    assert f"recorder stopped (SIGSTOP) mid-episode in {summary['recorder_stops']} episodes" in run.stdout
    for episode in result['episodes']:
        # Continued and stopped with SIGINT, every recorder ended.
        assert episode['recording_finished'], episode
    # ... and finalised its file.
    with BagReader(out / 'stopped_000.mcap') as reader:
        assert sum(1 for _ in reader.messages(topics=['/pcom'])) > 0


def test_kill_and_stop_recorder_are_one_at_a_time(capsys):
    import pytest
    from push_bringup import soak
    with pytest.raises(SystemExit) as stop:
        soak.main(['--episodes', '1', '--kill-recorder', '--stop-recorder'])
    assert stop.value.code == 2
    assert '--kill-recorder and --stop-recorder: one at a time' in capsys.readouterr().err


def test_a_fault_delay_needs_a_fault_and_a_number_of_seconds(capsys):
    import pytest
    from push_bringup import soak
    for argv, said in ((['--fault-delay', '0.1'], '--fault-delay: only with --kill-recorder or --stop-recorder'),
                       (['--stop-recorder', '--fault-delay', 'nan'], '--fault-delay: expected a finite number'),
                       (['--stop-recorder', '--fault-delay', '-1'], '--fault-delay: expected a finite number')):
        with pytest.raises(SystemExit) as stop:
            soak.main(['--episodes', '1'] + argv)
        assert stop.value.code == 2 and said in capsys.readouterr().err, argv
