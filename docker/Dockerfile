# A full ROS 2 Jazzy install (apt) with this workspace built on top.
#   docker build -f docker/Dockerfile -t push-unknown-objects .
#   docker run --rm -it push-unknown-objects ros2 run push_planner planner
# ROS comes from apt here; every other Python dependency from the same pinned
# requirements.txt the wheel set-up reads (its lines tagged "ros-wheel" are the ROS
# wheels, which apt replaces), except what docker/requirements-ubuntu-24.04.txt pins
# for this platform: apt's numpy 1.26, which apt's ROS Python extensions are built
# against (docker/image-requirements.sh prints the list).
FROM ros:jazzy-ros-base

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    PIP_DISABLE_PIP_VERSION_CHECK=1

RUN apt-get update && apt-get install -y --no-install-recommends \
      python3-pip python3-venv python3-dev build-essential cmake \
      ros-jazzy-rosbag2-storage-mcap ros-jazzy-foxglove-bridge ros-jazzy-composition-interfaces \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/push
COPY requirements.txt ./
COPY docker/requirements-ubuntu-24.04.txt docker/image-requirements.sh docker/
# A venv that still sees apt's rclpy, message packages and numpy. The Ubuntu 24.04
# pins are constraints too: nothing may pull a numpy 2 over apt's.
RUN python3 -m venv --system-site-packages /opt/push/venv \
    && bash docker/image-requirements.sh /opt/push > /tmp/requirements-image.txt \
    && /opt/push/venv/bin/pip install --no-cache-dir -r /tmp/requirements-image.txt \
         -c docker/requirements-ubuntu-24.04.txt \
    && source /opt/ros/jazzy/setup.bash \
    && /opt/push/venv/bin/python -c "import numpy; assert numpy.__version__ == '1.26.4', numpy.__version__; \
from sensor_msgs.msg import CameraInfo; CameraInfo(k=[0.0] * 9)"

COPY ros2_ws/src ros2_ws/src
RUN source /opt/ros/jazzy/setup.bash \
    && source /opt/push/venv/bin/activate \
    && cd ros2_ws \
    && colcon build --cmake-args -DBUILD_TESTING=OFF

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["bash"]
