"""argparse types of the ros2 command line: numbers with the ranges ros2cli and rosbag2 take."""
import argparse


def _checked(convert, test, requirement):
    def parse(text):
        value = convert(text)
        if not test(value):
            raise argparse.ArgumentTypeError(f'must be {requirement}, got {text}')
        return value
    parse.__name__ = convert.__name__     # argparse names the type in its messages
    return parse


positive_float = _checked(float, lambda v: v > 0, '> 0')
non_negative_float = _checked(float, lambda v: v >= 0, '>= 0')
non_negative_int = _checked(int, lambda v: v >= 0, '>= 0')
