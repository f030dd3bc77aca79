#!/bin/bash
# dump native stacks of the graph's perception and sim processes into $1
for name in perception sim; do
  pid=$(pgrep -f "lib/push_[a-z]*/$name --ros-args" | head -1)
  [ -z "$pid" ] && pid=$(pgrep -f "/$name --ros-args" | head -1)
  [ -n "$pid" ] && timeout 60 gdb -p $pid -batch -ex "thread apply all bt 25" > $1.$name.txt 2>&1
done
