"""Bringing the pushing graph up (launch file, wheel-install launcher), MCAP recording and replay, and the ros2 command for the wheel install."""
