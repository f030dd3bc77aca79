# Usage: copy memory_sitecustomize.py to a folder as sitecustomize.py, set PROBE_DIR to it, run this script.
cd "$(dirname "$0")/../../../.." && source env.bash && export ROS_DOMAIN_ID=0 PUSH_TRACEMALLOC=1 PYTHONPATH=$PROBE_DIR:$PYTHONPATH
rm -f /tmp/planner_snap_*
python -m push_bringup.soak --episodes 45 --report-every 5 --out /tmp/soak/mem45 > /tmp/soak/mem45.log 2>&1 &
for n in 5 20 45; do
  until grep -q "RSS after $n episodes" /tmp/soak/mem45.log; do sleep 0.5; done
  kill -USR1 $(pgrep -f "push_planner/planner --ros-args"); sleep 3
done
wait
