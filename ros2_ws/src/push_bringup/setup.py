from setuptools import find_packages, setup

package_name = 'push_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', ['launch/push_graph.launch.py']),
        ('share/' + package_name + '/layouts', ['layouts/push_graph.json']),
        ('share/' + package_name + '/config', ['config/graph.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='push maintainers',
    maintainer_email='maintainers@push-unknown-objects.invalid',
    description='Bringing the pushing graph up (launch file, wheel-install launcher), MCAP recording and replay, and the ros2 command for the wheel install.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            # The wheel install's `ros2` (see push_bringup/ros2cli.py): installed to
            # lib/push_bringup/, on PATH only through env.bash.
            'ros2 = push_bringup.ros2cli:main',
            # The live view: ros2 run push_bringup foxglove_bridge
            'foxglove_bridge = push_bringup.foxglove_bridge:main',
        ],
    },
)
