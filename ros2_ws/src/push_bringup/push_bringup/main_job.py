"""The main job: the node graph pushing a novel object to a target pose, recorded to MCAP.

Until the closed loop through the graph lands, this reports what the graph offers so
far: each node executable as `ros2 run` finds it, and the interfaces of push_msgs.
"""
import sys

from ament_index_python.packages import get_package_share_directory

from push_bringup.executables import ExecutableNotFound, find_executable

NODE_EXECUTABLES = [('push_sim', 'sim'), ('push_perception', 'perception'),
                    ('push_planner', 'ppe'), ('push_planner', 'planner')]


def main(argv=None):
    from pathlib import Path
    print('push_unknown_objects: the graph so far')
    ok = True
    for package, executable in NODE_EXECUTABLES:
        try:
            print(f'  ros2 run {package} {executable:<11} -> {find_executable(package, executable)}')
        except ExecutableNotFound as error:
            ok = False
            print(f'  ros2 run {package} {executable:<11} -> MISSING: {error}')
    share = Path(get_package_share_directory('push_msgs'))
    for kind in ('msg', 'action', 'srv'):
        names = ', '.join(p.stem for p in sorted((share / kind).glob(f'*.{kind}')))
        print(f'  push_msgs/{kind}: {names}')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
