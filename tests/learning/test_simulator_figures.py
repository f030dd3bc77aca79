"""The simulator's README figures come from committed result files, and the commands
that make those files run (a small speed run; the anisotropy cases are cheap)."""
from __future__ import annotations

import json
import pathlib

import pytest

from push_learning.evaluation import simulator_figures

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_the_readmes_simulator_blocks_are_the_committed_result_files():
    assert simulator_figures.ANISOTROPY_BLOCK[0] in (REPO / 'README.md').read_text()
    assert simulator_figures.publish(REPO / 'docs' / 'results', REPO / 'README.md', check=True) == 0, \
        'run python -m push_learning.evaluation.simulator_figures publish docs/results'


def test_speed_and_anisotropy_write_what_the_readme_is_made_from(tmp_path):
    speed, rotation = tmp_path / simulator_figures.SPEED_FILE, tmp_path / simulator_figures.ANISOTROPY_FILE
    assert simulator_figures.main(['speed', '--pushes', '20', '--processes', '1', '--no-progress',
                                   '--note', 'a test', '--out', str(speed)]) == 0
    document = json.loads(speed.read_text())
    assert [row['image_size'] for row in document['results']] == list(simulator_figures.IMAGE_SIZES)
    assert all(row['physics_ms'] > 0 and row['pool_per_s'] > 0 for row in document['results'])
    assert simulator_figures.main(['anisotropy', '--out', str(rotation)]) == 0
    rows = json.loads(rotation.read_text())['results']
    assert [(r['shape'], r['offset_m']) for r in rows] == list(simulator_figures.anisotropy.CASES)
    readme = tmp_path / 'README.md'
    readme.write_text('\n'.join(['# x', *simulator_figures.SPEED_BLOCK, *simulator_figures.ANISOTROPY_BLOCK, '']))
    assert simulator_figures.publish(tmp_path, readme, check=True) == 1      # empty blocks: out of date
    assert simulator_figures.publish(tmp_path, readme) == 0
    text = readme.read_text()
    assert '| 128 px (`--image-size 128`) |' in text and 'a test; load average' in text
    assert '| trapezoid | 1 cm |' in text
    assert simulator_figures.publish(tmp_path, readme, check=True) == 0
    speed.unlink()
    with pytest.raises(SystemExit, match='does not exist'):
        simulator_figures.publish(tmp_path, readme)
