from setuptools import find_packages, setup

package_name = 'push_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', ['config/fastdds_localhost.xml', 'config/fastdds_localhost_udp.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='push maintainers',
    maintainer_email='maintainers@push-unknown-objects.invalid',
    description='What the node processes share: how a node runs and stops on SIGINT/SIGTERM, its Fast DDS profile, QoS.',
    license='Apache-2.0',
)
