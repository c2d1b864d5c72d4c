"""scripts/topic.py against a live publisher in an isolated domain."""
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from ros_helpers import RosTestContext

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.serial
def test_topic_list_echo_hz():
    from nav_msgs.msg import Odometry

    ros = RosTestContext()
    pub = ros.node.create_publisher(Odometry, "/quad/odom", 10)
    n = [0]

    def tick():
        m = Odometry()
        m.header.frame_id = "world"
        m.pose.pose.position.z = 5.0 + n[0]
        m.pose.pose.orientation.w = 1.0
        n[0] += 1
        pub.publish(m)

    ros.node.create_timer(0.05, tick)  # 20 Hz, wall clock
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [ros.executor.spin_once(timeout_sec=0.05) for _ in iter(stop.is_set, True)], daemon=True)
    spinner.start()
    tool = [sys.executable, str(ROOT / "scripts" / "topic.py"), "--domain-id", str(ros.lease.domain_id)]
    try:
        # a list is what discovery has found within its spin time: on a loaded machine that may not be our
        # publisher yet, so list again until it is there (the condition itself), within a bound
        end = time.monotonic() + 60.0
        while True:
            r = subprocess.run(tool + ["list", "-t", "--spin-time", "1"], env=ros.env, capture_output=True, text=True,
                               timeout=60)
            assert r.returncode == 0, r.stderr
            if "/quad/odom [nav_msgs/msg/Odometry]" in r.stdout or time.monotonic() > end:
                break
        assert "/quad/odom [nav_msgs/msg/Odometry]" in r.stdout, f"topic.py list: /quad/odom not listed within 60 s: {r.stdout}"
        r = subprocess.run(tool + ["echo", "/quad/odom", "--once"], env=ros.env, capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        assert "header:\n  stamp:\n    sec: 0" in r.stdout and "frame_id: world" in r.stdout and r.stdout.rstrip().endswith("---")
        assert "    position:\n      x: 0.0" in r.stdout
        r = subprocess.run(tool + ["echo", "/quad/odom", "--once", "--field", "pose.pose.orientation.w"], env=ros.env,
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 0 and r.stdout.startswith("1.0\n---"), r.stdout
        r = subprocess.run(tool + ["hz", "/quad/odom", "--duration", "4"], env=ros.env, capture_output=True, text=True, timeout=60)
        rates = [float(line.split(":")[1]) for line in r.stdout.splitlines() if line.startswith("average rate")]
        assert r.returncode == 0 and rates and abs(rates[-1] - 20.0) < 1.0, r.stdout
        r = subprocess.run(tool + ["echo", "/nothing/here", "--once"], env=ros.env, capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and "no publisher of /nothing/here" in r.stderr
    finally:
        stop.set()
        spinner.join(2)
        ros.close()
