"""train_all --models: a subset of the models, and two runs with disjoint subsets
sharing one weights folder (FDE on a spare core beside CAP) keep one training log."""
from __future__ import annotations

import json

import pytest

from push_learning.training import train_all
from push_planner.models.checkpoint import load_checkpoint


@pytest.fixture(autouse=True)
def _clean_tree(monkeypatch):
    monkeypatch.setattr(train_all, 'git_state', lambda: {'commit': 'a' * 40, 'clean': True})


def test_disjoint_runs_share_one_training_log(dataset_dir, tmp_path):
    out = tmp_path / 'weights'
    common = ['--data', str(dataset_dir), '--out', str(out), '--threads', '1', '--no-progress']
    # The second model in training order first: the log keeps training order all the same.
    assert train_all.main([*common, '--models', 'fde_vcom', '--fde-vcom-epochs', '1']) == 0
    assert train_all.main([*common, '--models', 'fde', '--fde-epochs', '1']) == 0
    log = json.loads((out / 'training_log.json').read_text())
    assert list(log) == ['fde', 'fde_vcom']
    assert '--pcom-source vcom' in log['fde_vcom']['command'] and '--pcom-source' not in log['fde']['command']
    assert sorted(path.name for path in out.glob('*.pt')) == ['fde.pt', 'fde_vcom.pt']
    assert load_checkpoint(out / 'fde.pt')['metrics']['epochs_run'] == 1
    # A later run of both keeps the complete checkpoints and the entries they made.
    before = (out / 'fde.pt').read_bytes()
    assert train_all.main([*common, '--models', 'fde', 'fde_vcom']) == 0
    assert (out / 'fde.pt').read_bytes() == before
    assert json.loads((out / 'training_log.json').read_text()) == log


def test_ppe_without_cap_is_refused_before_training(dataset_dir, tmp_path, capsys):
    out = tmp_path / 'weights'
    with pytest.raises(SystemExit):
        train_all.main(['--data', str(dataset_dir), '--out', str(out), '--models', 'ppe'])
    assert 'cap.pt' in capsys.readouterr().err
    assert not out.exists()


def test_an_entry_from_a_checkpoint_does_not_replace_a_logged_one(tmp_path):
    log_path = tmp_path / 'training_log.json'
    train_all.record_in_log(log_path, 'ppe', {'command': 'trained', 'seconds': 2.0})
    train_all.record_in_log(log_path, 'cap', {'command': 'trained', 'seconds': 1.0})
    train_all.record_in_log(log_path, 'cap', {'command': 'from the checkpoint', 'seconds': 1.0}, replace=False)
    assert json.loads(log_path.read_text()) == {'cap': {'command': 'trained', 'seconds': 1.0},
                                                 'ppe': {'command': 'trained', 'seconds': 2.0}}
    assert not log_path.with_suffix('.json.tmp').exists()


def test_cap_encoder_channels_reach_cap_and_ppe(dataset_dir, tmp_path):
    out = tmp_path / 'weights'
    assert train_all.main(['--data', str(dataset_dir), '--out', str(out), '--threads', '1', '--no-progress',
                           '--models', 'cap', 'ppe', '--cap-epochs', '1', '--ppe-epochs', '1',
                           '--cap-encoder-channels', '8', '16']) == 0
    for name in ('cap', 'ppe'):
        assert load_checkpoint(out / f'{name}.pt')['model_config']['encoder']['channels'] == [8, 16], name
    log = json.loads((out / 'training_log.json').read_text())
    assert '--encoder-channels 8 16' in log['cap']['command']


@pytest.mark.parametrize('extra, message', [(['--encoder-channels', '0', '16'], 'must be >= 1'),
                                            (['--encoder', 'resnet18', '--encoder-channels', '8'], 'resnet18')])
def test_bad_encoder_channels_are_refused_before_training(tmp_path, capsys, extra, message):
    from push_learning.training import train_cap
    with pytest.raises(SystemExit):
        train_cap.main(['--data', str(tmp_path / 'data'), '--out', str(tmp_path / 'cap.pt'), *extra])
    assert message in capsys.readouterr().err
    assert not (tmp_path / 'cap.pt').exists()
