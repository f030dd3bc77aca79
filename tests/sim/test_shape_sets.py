"""Shape sets as data: the shipped ones by name, a user's from a JSON file, clear errors."""
import json

import numpy as np
import pytest

from push_sim import shapes
from push_sim.shape_sets import SHIPPED, load_shape_set

# A 6 x 3 cm block and an L, clockwise on purpose, in centimetres.
USER_SET = {'name': 'workshop', 'units': 'cm',
            'shapes': {'block': [[0, 0], [0, 3], [6, 3], [6, 0]],
                       'ell': [[0, 0], [0, 5], [2, 5], [2, 2], [5, 2], [5, 0]]}}


def write(tmp_path, document, name='set.json'):
    path = tmp_path / name
    path.write_text(document if isinstance(document, str) else json.dumps(document))
    return str(path)


def test_the_shipped_sets_by_name():
    assert {name: len(load_shape_set(name).names) for name in SHIPPED} == {'train': 9, 'novel': 7, 'dev': 7}
    novel = load_shape_set('novel')
    assert novel.names == tuple(sorted(shapes.NOVEL_SHAPES)) and novel.shipped
    assert novel.reset_shape('object3') == 'object3'           # the sim knows it by name
    np.testing.assert_array_equal(novel.polygon('object3'), shapes.get_shape('object3'))
    with pytest.raises(ValueError, match="'object1' is not in shape set 'dev'"):
        load_shape_set('dev').polygon('object1')
    with pytest.raises(ValueError, match='neither a shipped set'):
        load_shape_set('novell')


def test_a_user_set_is_read_oriented_centred_and_recorded(tmp_path):
    path = write(tmp_path, USER_SET)
    user = load_shape_set(path)
    assert user.name == 'workshop' and user.names == ('block', 'ell') and not user.shipped
    block = user.polygon('block')
    assert shapes.polygon_area(block) == pytest.approx(18e-4)            # counter-clockwise now, in m^2
    np.testing.assert_allclose(shapes.polygon_centroid(block), [0, 0], atol=1e-12)
    assert isinstance(user.reset_shape('ell'), np.ndarray)                # the sim gets the polygon
    record = user.record()
    assert record['source'] == path and len(record['sha256']) == 64 and record['shapes'] == ['block', 'ell']


@pytest.mark.parametrize('document, message', [
    ('{"shapes": ', 'not JSON'),
    ({'name': 'x'}, 'non-empty "shapes" object'),
    ({'shapes': {'a': [[0, 0], [1, 0], [0, 1]]}, 'colour': 'red'}, "unknown keys \\['colour'\\]"),
    ({'units': 'inch', 'shapes': USER_SET['shapes']}, 'units must be one of'),
    ({'units': 'cm', 'shapes': {'object1': USER_SET['shapes']['block']}}, "'object1': the name of a shipped shape"),
    ({'units': 'cm', 'shapes': {'two': [[0, 0], [1, 1]]}}, "'two': expected a list of at least 3"),
    ({'units': 'cm', 'shapes': {'bow': [[0, 0], [5, 5], [5, 0], [0, 5]]}}, "'bow': polygon: must be simple"),
    ({'units': 'm', 'shapes': {'huge': [[0, 0], [1, 0], [1, 1], [0, 1]]}}, "'huge': polygon: area"),
])
def test_a_bad_user_set_is_refused_naming_what_is_wrong(tmp_path, document, message):
    with pytest.raises(ValueError, match=message):
        load_shape_set(write(tmp_path, document))


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(ValueError, match='cannot read it'):
        load_shape_set(str(tmp_path / 'absent.json'))
