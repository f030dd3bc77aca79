"""The `torch_threads` parameter of the nodes that run models (planner, PPE)."""
import torch
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterValueException

from push_common.dataclass_parameters import ParameterError

#: One intra-op thread: the graph's processes share the machine's cores, and the models
#: are small. With torch's default (a thread per core) on two cores under the test
#: suite's load, a planner decision (N = 50) took 7.1 ms against 3.3 ms with one.
DEFAULT_TORCH_THREADS = 1


def declare_torch_threads(node) -> int:
    """Declare `torch_threads` on `node` and set torch's intra-op thread count from it;
    a value out of range is a ParameterError naming it (push_common.node_main)."""
    try:
        node.declare_parameter('torch_threads', DEFAULT_TORCH_THREADS, ParameterDescriptor(
            description="torch's intra-op threads in this process (torch.set_num_threads)", read_only=True,
            integer_range=[IntegerRange(from_value=1, to_value=256, step=1)]))
    except InvalidParameterValueException as error:
        raise ParameterError(f'torch_threads: {error}') from None
    threads = node.get_parameter('torch_threads').value
    torch.set_num_threads(threads)
    return threads
