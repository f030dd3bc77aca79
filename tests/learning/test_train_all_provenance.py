"""Shippable weights name their code: train_all refuses a tree with uncommitted changes."""
from __future__ import annotations

import pytest

from push_learning.training import train_all


def test_train_all_refuses_a_dirty_tree(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(train_all, 'git_state', lambda: {'commit': 'a' * 40, 'clean': False})
    with pytest.raises(SystemExit):
        train_all.main(['--data', str(tmp_path / 'data'), '--out', str(tmp_path / 'weights')])
    assert 'uncommitted changes' in capsys.readouterr().err
    assert not (tmp_path / 'weights').exists()
