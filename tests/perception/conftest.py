import os
import sys

# Import the helper module next to the tests, and the package from its source tree
# when it is not installed.
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.append(os.path.join(HERE, "..", "..", "ros2_ws", "src", "push_perception"))
