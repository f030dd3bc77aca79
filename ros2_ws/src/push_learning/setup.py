from setuptools import find_packages, setup

package_name = 'push_learning'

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
    description='Dataset collection in the simulator, training of CAP, FDE and PPE, and the evaluation '
                '(closed loop, Tables I-III, reports, model card): the learning side, apart from the runtime.',
    license='Apache-2.0',
)
