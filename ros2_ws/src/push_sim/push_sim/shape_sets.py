"""Named shape sets: the three shipped ones and any user set read from a JSON file.

A shape set is data, not code: the collector draws its objects from one (``train`` by
default), the evaluation's splits are two (``dev``, ``novel``), and a user adds objects
by writing a file, without touching the package:

    {
      "name": "kitchen",
      "units": "cm",
      "shapes": {
        "spatula_head": [[0, 0], [8, 0], [8, 3], [0, 3.5]],
        "lid_clip":     [[0, 0], [5, 0], [5, 2], [2, 2], [2, 4], [0, 4]]
      }
    }

``units`` is ``m``, ``cm`` or ``mm``; each polygon is simple, counter-clockwise or not
(it is oriented and re-centred on its area centroid, the VCOM of docs/contracts.md), and
within the limits of ``shapes.validate_polygon``. A user shape may not take a shipped
shape's name: a name means one polygon everywhere (results, bags, the sim's reset).

Whatever draws from a set keys its draws by the shape's name (see
push_learning.evaluation.trials), so adding a shape to a set changes no existing draw.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import pathlib
from typing import Mapping, Optional, Sequence, Union

import numpy as np

from push_sim import shapes

SHIPPED = {'train': shapes.TRAINING_SHAPES, 'novel': shapes.NOVEL_SHAPES, 'dev': shapes.DEV_SHAPES}
UNITS = {'m': 1.0, 'cm': 0.01, 'mm': 0.001}


@dataclasses.dataclass(frozen=True)
class ShapeSet:
    """Named polygons (object frame, metres, centred on the VCOM) and where they came from."""
    name: str
    polygons: Mapping[str, np.ndarray]
    source: str = 'shipped'          # 'shipped' or the JSON file's path
    sha256: Optional[str] = None     # of the JSON file (None for a shipped set)

    @property
    def names(self) -> tuple:
        return tuple(sorted(self.polygons))

    @property
    def shipped(self) -> bool:
        return self.source == 'shipped'

    def polygon(self, name: str) -> np.ndarray:
        """A copy of shape `name`'s polygon; ValueError naming the set's shapes otherwise."""
        try:
            return np.array(self.polygons[name], dtype=float)
        except KeyError:
            raise ValueError(f'shape: {name!r} is not in shape set {self.name!r}; '
                             f'its shapes are {list(self.names)}') from None

    def reset_shape(self, name: str) -> Union[str, np.ndarray]:
        """What PushWorld.reset and /sim/reset take for shape `name`: a shipped shape by
        name (the sim knows it), a user shape as its polygon."""
        polygon = self.polygon(name)
        return name if self.shipped else polygon

    def subset(self, names: Sequence[str]) -> 'ShapeSet':
        """The same set restricted to `names` (ValueError on a name not in it)."""
        return dataclasses.replace(self, polygons={name: self.polygon(name) for name in names})

    def record(self) -> dict:
        """What a result file or dataset card says about the set."""
        return {'name': self.name, 'source': self.source, 'sha256': self.sha256, 'shapes': list(self.names)}


def shipped_set(name: str) -> ShapeSet:
    try:
        return ShapeSet(name, SHIPPED[name])
    except KeyError:
        raise ValueError(f'shape set: {name!r} is neither a shipped set ({", ".join(SHIPPED)}) '
                         'nor a .json file') from None


def load_shape_set(spec: Union[str, pathlib.Path, ShapeSet]) -> ShapeSet:
    """A shipped set by name (`train`, `novel`, `dev`) or a user set from a JSON file
    (module docstring). ValueError says what is wrong, naming the file and the shape."""
    if isinstance(spec, ShapeSet):
        return spec
    spec = str(spec)
    if spec in SHIPPED or not spec.endswith('.json'):
        return shipped_set(spec)
    path = pathlib.Path(spec)
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise ValueError(f'shape set {spec}: cannot read it ({error.strerror})') from None
    try:
        document = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f'shape set {spec}: not JSON ({error})') from None
    if not isinstance(document, dict) or not isinstance(document.get('shapes'), dict) or not document['shapes']:
        raise ValueError(f'shape set {spec}: expected an object with a non-empty "shapes" object '
                         '{"name": [[x, y], ...], ...}')
    unknown = set(document) - {'name', 'units', 'shapes', 'description'}
    if unknown:
        raise ValueError(f'shape set {spec}: unknown keys {sorted(unknown)} (allowed: name, units, shapes, description)')
    units = document.get('units', 'm')
    if units not in UNITS:
        raise ValueError(f'shape set {spec}: units must be one of {list(UNITS)}, got {units!r}')
    polygons = {}
    for name, points in document['shapes'].items():
        polygons[name] = _user_polygon(spec, name, points, UNITS[units])
    set_name = document.get('name', path.stem)
    if not isinstance(set_name, str) or not set_name:
        raise ValueError(f'shape set {spec}: "name" must be a non-empty string')
    return ShapeSet(set_name, polygons, source=str(path), sha256=hashlib.sha256(raw).hexdigest())


def _user_polygon(spec, name, points, scale):
    where = f'shape set {spec}, shape {name!r}'
    if not name or not name.isprintable() or name != name.strip():
        raise ValueError(f'{where}: a name must be non-empty printable text without surrounding spaces')
    if name in shapes.ALL_SHAPES:
        raise ValueError(f'{where}: the name of a shipped shape; give the user shape a name of its own')
    try:
        polygon = np.asarray(points, dtype=float) * scale
    except (TypeError, ValueError):
        polygon = None
    if polygon is None or polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
        raise ValueError(f'{where}: expected a list of at least 3 [x, y] points')
    try:
        return shapes.centred(shapes.validate_polygon(polygon))   # centred also orients it CCW
    except ValueError as error:
        raise ValueError(f'{where}: {error}') from None
