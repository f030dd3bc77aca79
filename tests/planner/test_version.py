"""What counts as a dirty tree in the code version and the results' provenance."""
from push_planner.version import is_generated_output


def test_results_and_regenerated_markdown_do_not_make_the_code_dirty():
    assert is_generated_output('docs/results/cells/full-proposed-n50.json')
    assert is_generated_output('docs/diagnosis/translate_gap0.004.txt')
    assert is_generated_output('README.md') and is_generated_output('ros2_ws/src/push_planner/weights/MODEL_CARD.md')
    assert not is_generated_output('ros2_ws/src/push_planner/push_planner/planner.py')
    assert not is_generated_output('scripts/setup.sh') and not is_generated_output('requirements.txt')
    assert not is_generated_output('ros2_ws/src/push_planner/weights/cap.pt')
