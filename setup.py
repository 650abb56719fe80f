"""Setup for the ament_python package invdyn_ros."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'invdyn_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(include=['invdyn_ros', 'invdyn_ros.*']),
    # PEP 561: the package ships its type hints, so it is installed unzipped with py.typed.
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/urdf', glob('urdf/*.urdf')),
    ],
    install_requires=['setuptools'],
    # tools: the offline tools' optional parts (plots, invdyn_excite's optimiser, a progress
    # bar; invdyn_ros/bag/extras.py); invdyn_check --ray: the per-bag tasks on a Ray cluster
    # (tested with Ray 2.60); invdyn_sim: the MuJoCo simulation (tested with MuJoCo 4.2).
    extras_require={'tools': ['matplotlib', 'scipy', 'tqdm'], 'ray': ['ray>=2.9'],
                    'sim': ['mujoco>=3.2']},
    zip_safe=False,
    maintainer='invdyn_ros maintainers',
    maintainer_email='maintainers@invdyn-ros.invalid',
    description='RNEA inverse dynamics for ROS 2: feed-forward torques, gravity compensation, '
                'tip wrench, offline bag checks.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'invdyn_node = invdyn_ros.node.start:main',
            'invdyn_check = invdyn_ros.cli.check:main',
            'invdyn_play = invdyn_ros.cli.play:main',
            'invdyn_record = invdyn_ros.cli.record:main',
            'invdyn_identify = invdyn_ros.cli.identify:main',
            'invdyn_excite = invdyn_ros.cli.excite:main',
            'invdyn_sim = invdyn_ros.sim.node:main',
        ],
    },
)
