# A full ROS 2 Jazzy install (apt) with this workspace built on top.
#   docker build -f docker/Dockerfile -t push-unknown-objects .
#   docker run --rm -it push-unknown-objects ros2 run push_planner planner
# ROS comes from apt here; every other Python dependency from the same pinned
# requirements.txt the wheel set-up reads (its lines tagged "ros-wheel" are the ROS
# wheels, which apt replaces).
FROM ros:jazzy-ros-base

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    PIP_DISABLE_PIP_VERSION_CHECK=1

RUN apt-get update && apt-get install -y --no-install-recommends \
      python3-pip python3-venv python3-dev build-essential cmake \
      ros-jazzy-rosbag2-storage-mcap ros-jazzy-foxglove-bridge \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/push
COPY requirements.txt ./
# A venv that still sees apt's rclpy and message packages.
RUN python3 -m venv --system-site-packages /opt/push/venv \
    && grep -v 'ros-wheel' requirements.txt > /tmp/requirements-no-ros.txt \
    && /opt/push/venv/bin/pip install --no-cache-dir -r /tmp/requirements-no-ros.txt

COPY ros2_ws/src ros2_ws/src
RUN source /opt/ros/jazzy/setup.bash \
    && source /opt/push/venv/bin/activate \
    && cd ros2_ws \
    && colcon build --cmake-args -DBUILD_TESTING=OFF

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["bash"]
