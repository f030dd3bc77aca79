"""The Docker image and scripts/setup.sh install from one requirements file and build the same packages.

Docker cannot run here, so this keeps the Dockerfile honest by reading it.
"""
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DOCKERFILE = (REPO / 'docker' / 'Dockerfile').read_text()
SETUP = (REPO / 'scripts' / 'setup.sh').read_text()


def workspace_packages():
    return sorted(p.parent.name for p in (REPO / 'ros2_ws' / 'src').glob('*/package.xml'))


def test_both_install_from_requirements_txt():
    assert 'COPY requirements.txt' in DOCKERFILE
    # The image's list is requirements.txt less its ROS wheels (and the Ubuntu 24.04
    # pins, see test_docker_pins.py), made by docker/image-requirements.sh.
    assert 'bash docker/image-requirements.sh /opt/push > /tmp/requirements-image.txt' in DOCKERFILE
    assert "grep -v 'ros-wheel' \"$repo/requirements.txt\"" in (REPO / 'docker' / 'image-requirements.sh').read_text()
    assert '-r requirements.txt' in SETUP


def test_docker_skips_exactly_the_ros_wheels():
    lines = [l for l in (REPO / 'requirements.txt').read_text().splitlines()
             if l.strip() and not l.lstrip().startswith('#')]
    tagged = [l.split()[0] for l in lines if 'ros-wheel' in l]
    assert tagged and all(name.startswith('ros-jazzy-') for name in tagged)
    assert all('ros-wheel' in l for l in lines if l.startswith('ros-jazzy-'))


def test_both_build_every_workspace_package():
    packages = workspace_packages()
    assert packages == ['push_bringup', 'push_common', 'push_learning', 'push_msgs', 'push_perception', 'push_planner',
                        'push_sim']
    assert 'COPY ros2_ws/src ros2_ws/src' in DOCKERFILE
    # Neither build narrows the package set.
    for text in (DOCKERFILE, SETUP):
        assert 'colcon' in text and 'build' in text
        assert '--packages-select' not in text and '--packages-skip' not in text
    built = sorted(p.name for p in (REPO / 'ros2_ws' / 'install').iterdir()
                   if (p / 'share' / 'ament_index').is_dir())
    assert built == packages


def test_no_cmake_file_in_the_venv_names_the_wheel_builder():
    cmake_files = [p for p in (REPO / '.venv').rglob('*.cmake') if p.is_file()]
    assert len(cmake_files) > 100, 'the ROS wheels install hundreds of CMake files'
    naming = [str(p) for p in cmake_files if '/opt/python/' in p.read_text(errors='replace')]
    assert naming == []
