"""The main job's choice of object: a shape of a shipped set or of a user's JSON set,
refused with a message naming the set before any node starts."""
import json

import pytest

from push_bringup import main_job


@pytest.mark.parametrize('args, message', [
    (['--shape-set', 'novell'], "--shape-set: shape set: 'novell' is neither a shipped set"),
    (['--shape', 'dev_hook'], "'dev_hook' is not in shape set novel"),
    (['--shape-set', 'dev', '--shape', 'object1'], "'object1' is not in shape set dev; choose from ['dev_big_quad'"),
    (['--seed', '9001'], 'reserved for the evaluation'),
])
def test_a_bad_choice_of_object_stops_before_the_graph(capsys, args, message):
    with pytest.raises(SystemExit) as stopped:
        main_job.main(args)
    assert stopped.value.code == 2 and message in capsys.readouterr().err


def test_a_user_set_is_accepted_and_its_shape_checked(tmp_path, capsys):
    shape_file = tmp_path / 'workshop.json'
    shape_file.write_text(json.dumps({'units': 'cm', 'shapes': {'block': [[0, 0], [6, 0], [6, 3], [0, 3]]}}))
    with pytest.raises(SystemExit):
        main_job.main(['--shape-set', str(shape_file), '--shape', 'object1'])
    assert "choose from ['block']" in capsys.readouterr().err
