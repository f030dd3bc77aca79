"""The recorder's supervisor (push_bringup.recorder_supervisor), without a graph; the
kill itself is tested with a sim in test_recording.py."""
import argparse
import json

from push_bringup import recorder, recorder_supervisor


def test_only_plain_options_travel_to_the_recording_process():
    args = argparse.Namespace(topics=['/a'], all=False, output=None, polling_interval=100, flush_period=0.1,
                              handler=recorder.run)
    assert recorder_supervisor.plain_arguments(args) == {'topics': ['/a'], 'all': False, 'output': None,
                                                          'polling_interval': 100, 'flush_period': 0.1}
    json.dumps(recorder_supervisor.plain_arguments(args))


def test_the_recording_process_gets_the_arguments_and_its_exit_code_comes_back(capfd, tmp_path):
    # Valid for the supervisor's own check, refused by the recording process's: a file
    # that exists (an error before anything joins the graph), exit code 1.
    target = tmp_path / 'exists.mcap'
    target.write_bytes(b'')
    parser = argparse.ArgumentParser()
    recorder.add_arguments(parser)
    assert recorder_supervisor.supervise(parser.parse_args(['--topics', '/x', '-o', str(target)])) == 1
    assert f"output '{target}' already exists" in capfd.readouterr().err


def test_bad_options_are_refused_before_a_recording_process_starts(capfd):
    parser = argparse.ArgumentParser()
    recorder.add_arguments(parser)
    assert recorder.run(parser.parse_args(['-o', 'x.mcap'])) == 2     # no topic selection
    assert 'Need to specify at least one option' in capfd.readouterr().err
