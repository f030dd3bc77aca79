"""The soak command, small: two episodes on one graph, a recorder SIGKILLed in each."""
import json
import subprocess
import sys


def test_soak_reports_memory_latency_and_what_a_killed_recorder_kept(tmp_path):
    out = tmp_path / 'soak'
    run = subprocess.run([sys.executable, '-m', 'push_bringup.soak', '--episodes', '2', '--report-every', '1',
                          '--kill-recorder', '--out', str(out)], capture_output=True, text=True, timeout=400)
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


def test_the_readme_soak_block_is_generated_from_the_committed_results():
    from pathlib import Path
    from push_bringup import soak
    repo = Path(__file__).resolve().parents[2]
    results = sorted(str(p) for p in (repo / 'docs' / 'results').glob('soak*.json'))
    assert results, 'docs/results/soak.json is the README\'s source'
    assert soak.publish(results, repo / 'README.md', check=True) == 0, \
        'README out of date: python -m push_bringup.soak --publish ' + ' '.join(results)
