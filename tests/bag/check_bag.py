#!/usr/bin/env python3
"""Reads doorsim's ROS 2 bags with an independent reader: the `mcap` package and its ROS 2
decoder (`mcap-ros2-support`, which parses each channel's ros2msg schema itself).

Usage: check_bag.py BAG.mcap [--expect-camera]

Checks: the ros2 profile; every message decodes with its channel's schema; the topics,
types and frames doorsim documents; /scan ranges against the scan's own limits; /tf
chains map → odom → base_link; /cmd_vel and /odom once per control tick; stamps equal to
log times. Exit status 0 when all hold, 1 with the failed checks listed otherwise.
"""
import math
import sys
from collections import Counter, defaultdict

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

EXPECTED = {
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/odom": "nav_msgs/msg/Odometry",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/ground_truth/pose": "geometry_msgs/msg/PoseStamped",
    "/ground_truth/door_angle": "std_msgs/msg/Float64",
}
LASER = {"/scan": "sensor_msgs/msg/LaserScan"}
CAMERA = {
    "/camera/camera_info": "sensor_msgs/msg/CameraInfo",
}


def stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def main(argv):
    path = argv[1]
    expect_camera = "--expect-camera" in argv
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        check(header.profile == "ros2", f"profile {header.profile!r}, not 'ros2'")
        counts = Counter()
        types = {}
        tf_pairs = set()
        static_pairs = set()
        for schema, channel, message, ros in reader.iter_decoded_messages():
            topic = channel.topic
            counts[topic] += 1
            types[topic] = schema.name
            check(channel.message_encoding == "cdr", f"{topic}: encoding {channel.message_encoding}")
            if hasattr(ros, "header"):
                check(stamp_ns(ros.header) == message.log_time,
                      f"{topic}: stamp {stamp_ns(ros.header)} != log time {message.log_time}")
            if topic in ("/tf", "/tf_static"):
                for t in ros.transforms:
                    pair = (t.header.frame_id, t.child_frame_id)
                    (static_pairs if topic == "/tf_static" else tf_pairs).add(pair)
                    q = t.transform.rotation
                    norm = math.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2)
                    check(abs(norm - 1) < 1e-9, f"{topic}: {pair} quaternion norm {norm}")
            elif topic == "/scan":
                check(ros.header.frame_id == "laser", f"/scan frame {ros.header.frame_id}")
                n = round((ros.angle_max - ros.angle_min) / ros.angle_increment) + 1
                check(n == len(ros.ranges), f"/scan: {len(ros.ranges)} ranges, angles say {n}")
                valid = [r for r in ros.ranges if math.isfinite(r)]
                check(len(valid) > 0, "/scan: no finite range")
                check(all(ros.range_min <= r <= ros.range_max for r in valid),
                      "/scan: a finite range outside [range_min, range_max]")
            elif topic == "/odom":
                check((ros.header.frame_id, ros.child_frame_id) == ("odom", "base_link"),
                      f"/odom frames {ros.header.frame_id} -> {ros.child_frame_id}")
            elif topic == "/camera/camera_info":
                check(ros.k[0] > 0 and ros.k[8] == 1.0, f"/camera/camera_info K {list(ros.k)}")
            elif topic in ("/camera/image_raw", "/camera/depth/image_raw"):
                size = {"mono8": 1, "32FC1": 4}.get(ros.encoding)
                check(size is not None, f"{topic}: encoding {ros.encoding}")
                if size:
                    check(ros.step == ros.width * size and len(ros.data) == ros.step * ros.height,
                          f"{topic}: {len(ros.data)} bytes for {ros.width}x{ros.height} step {ros.step}")

    expected = dict(EXPECTED)
    if counts["/scan"]:
        expected.update(LASER)
    if expect_camera:
        expected.update(CAMERA)
        check(counts["/camera/image_raw"] + counts["/camera/depth/image_raw"] > 0,
              "no camera image")
    for topic, name in expected.items():
        check(counts[topic] > 0, f"no message on {topic}")
        if counts[topic]:
            check(types[topic] == name, f"{topic}: type {types[topic]}, not {name}")
    check(counts["/cmd_vel"] == counts["/odom"], f"{counts['/cmd_vel']} /cmd_vel, {counts['/odom']} /odom")
    check(("map", "odom") in tf_pairs and ("odom", "base_link") in tf_pairs, f"/tf pairs {sorted(tf_pairs)}")
    check(("base_link", "laser") in static_pairs, f"/tf_static pairs {sorted(static_pairs)}")
    if expect_camera:
        check(("base_link", "camera_optical_frame") in tf_pairs, "no camera transform on /tf")

    summary = ", ".join(f"{t} {n}" for t, n in sorted(counts.items()))
    if failures:
        print(f"{path}: FAILED\n  " + "\n  ".join(failures))
        return 1
    print(f"{path}: ok ({summary})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
