"""The model nodes' `torch_threads` parameter: one intra-op thread unless told."""
import pytest
import rclpy
import torch
from rclpy.parameter import Parameter

from push_common.dataclass_parameters import ParameterError
from push_planner.torch_threads import declare_torch_threads


@pytest.fixture
def context():
    context = rclpy.Context()
    rclpy.init(context=context)
    threads = torch.get_num_threads()
    yield context
    torch.set_num_threads(threads)
    rclpy.shutdown(context=context)


def make_node(context, **overrides):
    return rclpy.create_node('torch_threads_test', context=context, start_parameter_services=False,
                             parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])


def test_one_thread_by_default_and_the_parameter_sets_torch(context):
    torch.set_num_threads(2)
    node = make_node(context)
    try:
        assert declare_torch_threads(node) == 1 and torch.get_num_threads() == 1
    finally:
        node.destroy_node()
    node = make_node(context, torch_threads=2)
    try:
        assert declare_torch_threads(node) == 2 and torch.get_num_threads() == 2
        assert node.describe_parameter('torch_threads').read_only
    finally:
        node.destroy_node()


def test_zero_threads_is_refused(context):
    node = make_node(context, torch_threads=0)
    try:
        with pytest.raises(ParameterError, match='^torch_threads: '):
            declare_torch_threads(node)
    finally:
        node.destroy_node()
