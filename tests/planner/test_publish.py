"""The README's results and the model card are generated from the committed result files."""
from __future__ import annotations

import pathlib

import pytest

from push_learning.evaluation import publish

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_published_results_match_the_committed_result_files():
    targets = publish.targets(REPO)
    randomised = REPO / 'ros2_ws/src/push_planner/weights_randomised'
    assert set(targets) == {REPO / 'README.md', REPO / 'ros2_ws/src/push_planner/weights/MODEL_CARD.md',
                            *([randomised / 'MODEL_CARD.md'] if (randomised / 'cap.pt').is_file() else [])}
    for path, text in targets.items():
        assert path.is_file() and path.read_text() == text, (f'{path.relative_to(REPO)} is not what docs/results generates: '
                                          'run python -m push_learning.evaluation.publish')


def test_the_readme_block_needs_its_markers():
    with pytest.raises(ValueError, match='markers'):
        publish.with_block('# no markers here\n', publish.readme_block(REPO / 'docs' / 'results'))


def test_the_readme_reports_the_test_split_only():
    block = publish.readme_block(REPO / 'docs' / 'results')
    assert 'split `dev`' not in block and 'dev_' not in block


def test_the_readmes_learning_metrics_are_the_shipped_checkpoints():
    """The held-out metrics are generated from the checkpoints: a number typed into the
    block, or a checkpoint replaced without rerunning publish, fails here."""
    block = publish.learning_block(REPO / 'ros2_ws/src/push_planner/weights')
    assert block in (REPO / 'README.md').read_text()
    assert '| FDE with PCOM: position / orientation error (mean) |' in block and '6.29 mm / 3.03°' in block
