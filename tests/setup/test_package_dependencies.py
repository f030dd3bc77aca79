"""Each package's package.xml names exactly the project packages its code imports.

The layering the README describes (push_planner, the runtime, needs neither the simulator
nor the learning side) is only real if the declared dependencies say it and the code
keeps to them: a robot install resolves package.xml, not our intentions.
"""
import ast
import pathlib
import xml.etree.ElementTree as ElementTree

import pytest

SRC = pathlib.Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src'
PROJECT = sorted(p.name for p in SRC.iterdir() if (p / 'package.xml').is_file())
PYTHON_PACKAGES = [name for name in PROJECT if (SRC / name / 'setup.py').is_file()]
# Executables a package starts (a launcher), not modules it imports.
STARTED_NOT_IMPORTED = {'push_bringup': {'push_sim', 'push_perception', 'push_planner'}}


def declared(package):
    root = ElementTree.parse(SRC / package / 'package.xml').getroot()
    return {e.text.strip() for tag in ('depend', 'exec_depend') for e in root.iter(tag)} & set(PROJECT)


def imported(package):
    names = set()
    for path in (SRC / package / package).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names |= {alias.name.split('.')[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names.add(node.module.split('.')[0])
    return (names & set(PROJECT)) - {package}


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_package_xml_declares_exactly_the_project_packages_imported(package):
    uses = imported(package) | STARTED_NOT_IMPORTED.get(package, set())
    assert declared(package) == uses, (f'{package}/package.xml declares {sorted(declared(package))}, '
                                      f'the code uses {sorted(uses)}')


def test_the_runtime_needs_no_simulator_and_no_learning_code():
    assert not declared('push_planner') & {'push_sim', 'push_learning'}
    assert declared('push_planner') <= {'push_common', 'push_msgs', 'push_perception'}
