import glob

from setuptools import find_packages, setup

package_name = 'push_planner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # The shipped model weights and their model card.
        ('share/' + package_name + '/weights', glob.glob('weights/*.pt') + glob.glob('weights/*.md') + glob.glob('weights/*.json')),
        # Weights trained on domain-randomised data (an extension; never the default).
        ('share/' + package_name + '/weights_randomised',
         glob.glob('weights_randomised/*.pt') + glob.glob('weights_randomised/*.md') + glob.glob('weights_randomised/*.json')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='push maintainers',
    maintainer_email='maintainers@push-unknown-objects.invalid',
    description='The runtime: CAP, FDE and PPE models at inference, the 2-stage planner library, and the PPE and '
                'planner nodes (dataset, training and evaluation are in push_learning).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'planner = push_planner.planner_node:main',
            'ppe = push_planner.ppe_node:main',
        ],
    },
)
