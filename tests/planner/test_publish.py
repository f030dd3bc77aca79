"""The README's results and the model card are generated from the committed result files."""
from __future__ import annotations

import pathlib

import pytest

from push_learning.evaluation import publish

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_published_results_match_the_committed_result_files():
    targets = publish.targets(REPO)
    assert set(targets) == {REPO / 'README.md', REPO / 'ros2_ws/src/push_planner/weights/MODEL_CARD.md'}
    for path, text in targets.items():
        assert path.read_text() == text, (f'{path.relative_to(REPO)} is not what docs/results generates: '
                                          'run python -m push_learning.evaluation.publish')


def test_the_readme_block_needs_its_markers():
    with pytest.raises(ValueError, match='markers'):
        publish.with_block('# no markers here\n', publish.readme_block(REPO / 'docs' / 'results'))


def test_the_readme_reports_the_test_split_only():
    block = publish.readme_block(REPO / 'docs' / 'results')
    assert 'split `dev`' not in block and 'dev_' not in block
