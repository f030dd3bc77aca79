from setuptools import find_packages, setup

package_name = 'push_perception'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='push maintainers',
    maintainer_email='maintainers@push-unknown-objects.invalid',
    description='Object masks, VCOM, contour, pose tracking and contact features from overhead images, as a library and a node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'perception = push_perception.perception_node:main',
        ],
    },
)
