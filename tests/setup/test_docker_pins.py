"""The Docker image keeps Ubuntu 24.04's numpy, which apt's ROS 2 Jazzy Python extensions
are built against (the generated message modules use numpy's C API for array fields):
its install list pins numpy to apt's version, passes the pins as constraints, drops
requirements.txt's numpy 2 and every pin that needs numpy 2, and the build checks the
numpy it ends with by creating a message with an array field.

Docker cannot run here; these tests read the Dockerfile and run the script that makes
the image's list (docker/image-requirements.sh)."""
import re
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DOCKERFILE = (REPO / 'docker' / 'Dockerfile').read_text()
PINS = REPO / 'docker' / 'requirements-ubuntu-24.04.txt'
# Ubuntu 24.04 (noble): python3-numpy 1:1.26.4+ds-6ubuntu1, what ros-jazzy-* debs link against.
UBUNTU_24_04_NUMPY = '1.26.4'
# Pins of requirements.txt whose wheels require numpy>=2 (PyPI metadata):
# opencv-python-headless 5.x ("numpy>=2").
NEEDS_NUMPY_2 = re.compile(r'^opencv-python-headless==5\.')


def requirement_lines(text):
    return [line.strip() for line in text.splitlines() if line.strip() and not line.lstrip().startswith('#')]


def name_of(line):
    return re.match(r'[A-Za-z0-9_.-]+', line).group(0).lower()


def image_requirements():
    result = subprocess.run(['bash', str(REPO / 'docker' / 'image-requirements.sh')], capture_output=True,
                            text=True, check=True, timeout=30)
    return requirement_lines(result.stdout)


def test_the_image_pins_numpy_to_ubuntu_24_04s():
    pins = requirement_lines(PINS.read_text())
    assert f'numpy=={UBUNTU_24_04_NUMPY}' in pins
    numpy_lines = [line for line in image_requirements() if name_of(line) == 'numpy']
    assert numpy_lines == [f'numpy=={UBUNTU_24_04_NUMPY}']


def test_the_image_list_is_requirements_txt_less_ros_wheels_with_the_pins_in_their_place():
    pinned = {name_of(line) for line in requirement_lines(PINS.read_text())}
    wanted = [line for line in requirement_lines((REPO / 'requirements.txt').read_text())
              if 'ros-wheel' not in line and name_of(line) not in pinned]
    image = image_requirements()
    assert image == wanted + requirement_lines(PINS.read_text())
    assert not any('ros-wheel' in line or line.startswith('ros-jazzy-') for line in image)
    # Every pinned package appears once, with the Ubuntu 24.04 pin.
    assert sorted(name_of(line) for line in image if name_of(line) in pinned) == sorted(pinned)


def test_nothing_in_the_image_list_needs_numpy_2():
    assert not [line for line in image_requirements() if NEEDS_NUMPY_2.match(line)]
    assert any(NEEDS_NUMPY_2.match(line) for line in requirement_lines((REPO / 'requirements.txt').read_text())), \
        'requirements.txt no longer pins OpenCV 5: drop its override in docker/requirements-ubuntu-24.04.txt?'


def test_the_dockerfile_installs_the_list_under_the_pins_and_checks_numpy():
    assert 'COPY docker/requirements-ubuntu-24.04.txt docker/image-requirements.sh docker/' in DOCKERFILE
    assert re.search(r'pip install --no-cache-dir -r /tmp/requirements-image\.txt \\\n\s+'
                     r'-c docker/requirements-ubuntu-24\.04\.txt', DOCKERFILE)
    assert 'python3 -m venv --system-site-packages' in DOCKERFILE
    assert f"assert numpy.__version__ == '{UBUNTU_24_04_NUMPY}'" in DOCKERFILE
    assert 'CameraInfo(k=[0.0] * 9)' in DOCKERFILE
    # The launch file needs composition_interfaces (launch_ros imports it).
    assert 'ros-jazzy-composition-interfaces' in DOCKERFILE
