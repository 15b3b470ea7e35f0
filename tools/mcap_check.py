#!/usr/bin/env python3
"""Cross-check terralearn's MCAP reading and writing with the official
Python packages (PyPI `mcap`, `mcap-ros2-support`; issue 17).

  tools/mcap_check.py fixtures OUT_DIR
      Write the small robot bags the Rust tests read
      (crates/terra_ros/tests/fixtures): ROS 2 messages encoded by
      mcap-ros2-support from the .msg definitions below (written here
      independently of terra_ros's schema texts), unchunked, chunked with
      zstd and with lz4, plus `expected.json` with the values the importer
      must recover.
  tools/mcap_check.py verify-log BAG LOG_DIR
      Decode a bag terralearn wrote (`simulate --format mcap`) with the
      official decoder and compare it with the log's own files.
  tools/mcap_check.py verify-run RUN_MCAP [PNG]
      Decode `run --mcap-out` output and check the map grids, path and
      notes parse into the expected messages; with PNG, draw the last grid
      (its red/green/blue/alpha fields, as Foxglove's "RGBA fields" mode
      shows them, forward to the right), the path and where each
      proprioceptive label arrived (blue squares) into that image.

Prints what it checked; exits non-zero on any mismatch.
"""
import json
import math
import struct
import sys
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory

SEP = "\n" + "=" * 80 + "\n"
TIME = "int32 sec\nuint32 nanosec\n"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
DEFS = {
    "sensor_msgs/msg/JointState": [
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
    ],
    "sensor_msgs/msg/Imu": [
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
        "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
        "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n",
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"),
        ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ],
    "nav_msgs/msg/Odometry": [
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
        "geometry_msgs/TwistWithCovariance twist\n",
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose pose\nfloat64[36] covariance\n"),
        ("geometry_msgs/Pose", "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"),
        ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
        ("geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"),
        ("geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist twist\nfloat64[36] covariance\n"),
        ("geometry_msgs/Twist", "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n"),
        ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ],
    "sensor_msgs/msg/Image": [
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n"
        "uint32 step\nuint8[] data\n",
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
    ],
    "sensor_msgs/msg/CompressedImage": [
        "std_msgs/Header header\nstring format\nuint8[] data\n",
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
    ],
    "sensor_msgs/msg/CameraInfo": [
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\n"
        "float64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\n"
        "sensor_msgs/RegionOfInterest roi\n",
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("sensor_msgs/RegionOfInterest",
         "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"),
    ],
    "sensor_msgs/msg/PointCloud2": [
        "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\n"
        "bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n",
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("sensor_msgs/PointField", "string name\nuint32 offset\nuint8 datatype\nuint32 count\n"),
    ],
    "std_msgs/msg/String": ["string data\n"],
}

W, H = 32, 24
FX, FY, CX, CY, BASELINE = 40.0, 40.0, 15.5, 11.5, 0.19
T0 = 1_700_000_000_000_000_000  # bag time of the first message, ns (a Unix time, as real bags have)


def msgdef(name):
    main, *deps = DEFS[name]
    return main + "".join(f"{SEP}MSG: {d}\n{text}" for d, text in deps)


def stamp(t_ns):
    return {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000}


def quat_from_yaw(yaw):
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def left_image(k):
    v, u = np.mgrid[0:H, 0:W]
    img = np.stack([(u * 7 + k) % 256, (v * 11) % 256, (u + v + 3 * k) % 256], axis=-1)
    return img.astype(np.uint8)


def depth_image(k):
    v, _ = np.mgrid[0:H, 0:W]
    z = (1.0 + 0.05 * v + 0.01 * k).astype(np.float32)
    z[0, :4] = np.nan  # no stereo match
    return z


def write_fixture(path, compression, chunked, range_kind):
    with open(path, "wb") as f:
        w = Writer(f, compression=compression, use_chunking=chunked, chunk_size=64 * 1024)
        w.start(profile="ros2", library="tools/mcap_check.py")
        schemas, enc, channels = {}, {}, {}
        for name in DEFS:
            schemas[name] = w.register_schema(name=name, encoding="ros2msg", data=msgdef(name).encode())
            enc[name] = serialize_dynamic(name, msgdef(name))[name]

        def put(topic, ty, t_ns, msg):
            if topic not in channels:
                channels[topic] = w.register_channel(topic=topic, message_encoding="cdr", schema_id=schemas[ty])
            w.add_message(channels[topic], log_time=t_ns, publish_time=t_ns, data=enc[ty](msg))

        events = []
        for k in range(200):  # joint states, 50 Hz, 4 s
            events.append((T0 + k * 20_000_000, "js", k))
        for k in range(400):  # IMU, 100 Hz
            events.append((T0 + k * 10_000_000 + 3_000_000, "imu", k))
        for k in range(80):  # odometry, 20 Hz
            events.append((T0 + k * 50_000_000 + 1_000_000, "odom", k))
        for k in range(8):  # cameras, 2 Hz
            events.append((T0 + k * 500_000_000 + 5_000_000, "cam", k))
        events.append((T0 + 7_000_000, "diag", 0))
        events.sort()
        hdr = lambda t, frame: {"stamp": stamp(t), "frame_id": frame}
        for t, kind, k in events:
            if kind == "js":
                put("/joint_states", "sensor_msgs/msg/JointState", t, {
                    "header": hdr(t, "base_link"),
                    "name": ["front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel"],
                    "position": [0.1 * k, 0.1 * k + 0.01, 0.1 * k + 0.02, 0.1 * k + 0.03],
                    "velocity": [5.0, 5.0, 5.0, 5.0],
                    "effort": [1.0, 2.0 + 0.01 * k, 3.0, 4.0],
                })
            elif kind == "imu":
                put("/imu/data", "sensor_msgs/msg/Imu", t, {
                    "header": hdr(t, "imu_link"),
                    "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                    "orientation_covariance": [0.0] * 9,
                    "angular_velocity": {"x": 0.0, "y": 0.0, "z": 0.0},
                    "angular_velocity_covariance": [0.0] * 9,
                    "linear_acceleration": {"x": 0.1 * math.sin(k), "y": 0.0, "z": 9.81 + 0.001 * k},
                    "linear_acceleration_covariance": [0.0] * 9,
                })
            elif kind == "odom":
                put("/odom", "nav_msgs/msg/Odometry", t, {
                    "header": hdr(t, "odom"),
                    "child_frame_id": "base_link",
                    "pose": {"pose": {"position": {"x": 0.05 * k, "y": 0.01 * k, "z": 0.0},
                                      "orientation": quat_from_yaw(0.01 * k)},
                             "covariance": [0.0] * 36},
                    "twist": {"twist": {"linear": {"x": 1.0, "y": 0.0, "z": 0.0},
                                        "angular": {"x": 0.0, "y": 0.0, "z": 0.2}},
                              "covariance": [0.0] * 36},
                })
            elif kind == "cam":
                img = left_image(k)
                info = lambda tx: {
                    "header": hdr(t, "camera_left_optical"), "height": H, "width": W,
                    "distortion_model": "plumb_bob", "d": [0.0] * 5,
                    "k": [FX, 0, CX, 0, FY, CY, 0, 0, 1], "r": [1, 0, 0, 0, 1, 0, 0, 0, 1],
                    "p": [FX, 0, CX, tx, 0, FY, CY, 0, 0, 0, 1, 0], "binning_x": 0, "binning_y": 0,
                    "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False},
                }
                put("/camera/left/camera_info", "sensor_msgs/msg/CameraInfo", t, info(0.0))
                put("/camera/right/camera_info", "sensor_msgs/msg/CameraInfo", t, info(-FX * BASELINE))
                put("/camera/left/image_raw", "sensor_msgs/msg/Image", t, {
                    "header": hdr(t, "camera_left_optical"), "height": H, "width": W, "encoding": "rgb8",
                    "is_bigendian": 0, "step": W * 3, "data": img.tobytes(),
                })
                put("/camera/right/image_raw", "sensor_msgs/msg/Image", t, {
                    "header": hdr(t, "camera_right_optical"), "height": H, "width": W, "encoding": "bgr8",
                    "is_bigendian": 0, "step": W * 3, "data": img[:, :, ::-1].tobytes(),
                })
                z = depth_image(k)
                if range_kind == "depth":
                    put("/camera/depth", "sensor_msgs/msg/Image", t, {
                        "header": hdr(t, "camera_left_optical"), "height": H, "width": W, "encoding": "32FC1",
                        "is_bigendian": 0, "step": W * 4, "data": z.tobytes(),
                    })
                else:
                    v, u = np.mgrid[0:H, 0:W]
                    pts = np.stack([(u - CX) * z / FX, (v - CY) * z / FY, z], axis=-1).astype(np.float32)
                    # a padded point layout (x y z pad), as many drivers send
                    padded = np.zeros((H, W, 4), np.float32)
                    padded[:, :, :3] = pts
                    put("/camera/depth", "sensor_msgs/msg/PointCloud2", t, {
                        "header": hdr(t, "camera_left_optical"), "height": H, "width": W,
                        "fields": [{"name": n, "offset": 4 * i, "datatype": 7, "count": 1}
                                   for i, n in enumerate("xyz")],
                        "is_bigendian": False, "point_step": 16, "row_step": 16 * W,
                        "data": padded.tobytes(), "is_dense": False,
                    })
            else:
                put("/diagnostics", "std_msgs/msg/String", t, {"data": "all good"})
        w.finish()


def fixtures(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    variants = {
        "robot_unchunked.mcap": (CompressionType.NONE, False, "depth"),
        "robot_zstd.mcap": (CompressionType.ZSTD, True, "depth"),
        "robot_lz4_cloud.mcap": (CompressionType.LZ4, True, "cloud"),
    }
    for name, (comp, chunked, rk) in variants.items():
        write_fixture(out / name, comp, chunked, rk)
        print(f"wrote {out / name} ({(out / name).stat().st_size} bytes)")
    k = 5
    z = depth_image(k)
    v, u = 10, 7
    expected = {
        "t0_ns": T0,
        "joint_states": 200, "imu": 400, "odometry": 80, "frames": 8,
        "torque_nm_at_10": 2.0 + 0.01 * 10,
        "encoder_fl_at_10": 0.1 * 10,
        "odometry_at_20": {"t_s": (20 * 50_000_000 + 1_000_000) / 1e9, "x_m": 0.05 * 20,
                           "y_m": -0.01 * 20, "yaw_rad": -0.01 * 20},
        "accel_z_at_7": 9.81 + 0.001 * 7,
        "frame_5": {"t_s": (5 * 500_000_000 + 5_000_000) / 1e9, "rgb_at_3_4": left_image(5)[3, 4].tolist(),
                    "point_at_10_7": [float((u - CX) * z[v, u] / FX), float((v - CY) * z[v, u] / FY),
                                      float(z[v, u])]},
        "baseline_m": BASELINE,
    }
    (out / "expected.json").write_text(json.dumps(expected, indent=2) + "\n")
    print(f"wrote {out / 'expected.json'}")


def decoded(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, ros in reader.iter_decoded_messages():
            yield channel.topic, schema.name, message, ros


def fail(msg):
    print("MISMATCH:", msg)
    sys.exit(1)


def verify_log(bag, log_dir):
    log_dir = Path(log_dir)
    odo = np.load(log_dir / "odometry.npy")
    torque = np.load(log_dir / "torque.npy")
    frames = np.load(log_dir / "stereo" / "frames.npy") if (log_dir / "stereo" / "frames.npy").exists() else None
    got = {"/odom": [], "/wheels/torque": [], "/stereo/left/image_raw": [], "/stereo/points": []}
    types = {}
    for topic, schema, message, ros in decoded(bag):
        types[topic] = schema
        if topic == "/odom":
            p = ros.pose.pose.position
            q = ros.pose.pose.orientation
            t = ros.header.stamp.sec + ros.header.stamp.nanosec * 1e-9
            got[topic].append((t, p.x, p.y, p.z, q.x, q.y, q.z, q.w))
        elif topic == "/wheels/torque":
            got[topic].append((ros.header.stamp.sec + ros.header.stamp.nanosec * 1e-9, ros.effort[0]))
        elif topic == "/stereo/left/image_raw" and len(got[topic]) < 3:
            img = np.frombuffer(bytes(ros.data), np.uint8).reshape(ros.height, ros.width, 3)
            got[topic].append(img)
        elif topic == "/stereo/points" and len(got[topic]) < 1:
            pts = np.frombuffer(bytes(ros.data), np.float32).reshape(ros.height, ros.width, 3)
            got[topic].append(pts)
    o = np.array(got["/odom"])
    if len(o) != len(odo):
        fail(f"{len(o)} odometry messages, the log has {len(odo)}")
    if not np.allclose(o[:, 0], odo[:, 0], atol=1e-9):
        fail("odometry times differ")
    # REP 103: x forward, y left, z up; terralearn: y right, z down.
    if not (np.array_equal(o[:, 1], odo[:, 1]) and np.array_equal(o[:, 2], -odo[:, 2])
            and np.array_equal(o[:, 3], -odo[:, 3])):
        fail("odometry positions differ")
    yaw = np.arctan2(2 * (o[:, 7] * o[:, 6] + o[:, 4] * o[:, 5]), 1 - 2 * (o[:, 5] ** 2 + o[:, 6] ** 2))
    if not np.allclose(-yaw, odo[:, 6], atol=1e-12):
        fail("odometry yaw differs")
    t = np.array(got["/wheels/torque"])
    if len(t) != len(torque) or not np.array_equal(t[:, 1], torque[:, 1]):
        fail("torque differs")
    print(f"odometry: {len(o)} messages match (positions exact, yaw within 1e-12 rad)")
    print(f"torque: {len(t)} messages match exactly")
    if frames is not None and got["/stereo/left/image_raw"]:
        import cv2  # opencv-python-headless, as tools/stereo_vs_opencv.py

        ref = cv2.imread(str(log_dir / "stereo" / "000000_left.png"), cv2.IMREAD_COLOR)[:, :, ::-1]
        if not np.array_equal(ref, got["/stereo/left/image_raw"][0]):
            fail("stereo frame 0 differs from its PNG")
        print("stereo frame 0: image matches its PNG")
        rng = log_dir / "stereo" / "000000_range.npy"
        if rng.exists() and got["/stereo/points"]:
            ref = np.load(rng)
            a, b = np.nan_to_num(ref, nan=-7.0), np.nan_to_num(got["/stereo/points"][0], nan=-7.0)
            if not np.array_equal(a, b):
                fail("stereo frame 0 range differs from the point cloud")
            print("stereo frame 0: point cloud matches its range file")
    for topic, schema in sorted(types.items()):
        print(f"  {topic}: {schema}")


def render_grid(g, poses, png, labels=()):
    import cv2

    rows = len(g.data) // g.row_stride
    cells = np.frombuffer(bytes(g.data), np.uint8).reshape(rows, g.column_count, g.cell_stride)
    off = {f.name: f.offset for f in g.fields}
    rgb = np.stack([cells[:, :, off[c]] for c in ("red", "green", "blue")], axis=-1)
    alpha = cells[:, :, off["alpha"]]
    rgb[alpha == 0] = 255
    scale = 12
    img = np.kron(rgb, np.ones((scale, scale, 1), np.uint8))  # row = right, column = forward
    cs, ox, oy = g.cell_size.x, g.pose.position.x, g.pose.position.y
    for p in poses.poses:
        # grid frame: x forward from the corner, y (rotated half a turn) to the right
        c = (p.position.x - ox) / cs * scale
        r = (oy - p.position.y) / cs * scale
        if 0 <= r < img.shape[0] and 0 <= c < img.shape[1]:
            img[int(r), int(c)] = (0, 0, 0)
    for _, l in labels:  # where each label arrived: a small blue square
        c = int((l.position.x - ox) / cs * scale)
        r = int((oy - l.position.y) / cs * scale)
        if 2 <= r < img.shape[0] - 2 and 2 <= c < img.shape[1] - 2:
            img[r - 2:r + 3, c - 2:c + 3] = (20, 60, 220)
    cv2.imwrite(str(png), img[:, :, ::-1])
    print(f"drew {png}: {g.column_count} x {rows} cells, forward to the right, right downward")


def check_labels(labels):
    """The proprioceptive labels of `run --mcap-out`: in time order, each
    with the values its labeler gives (NaN for the others)."""
    by = {}
    last = -1
    for log_time, l in labels:
        stamp = l.stamp.sec * 10**9 + l.stamp.nanosec
        start = l.start.sec * 10**9 + l.start.nanosec
        if log_time < last:
            fail(f"label log times out of order at {log_time}")
        last = log_time
        if not start <= stamp:
            fail(f"label interval ends before it starts ({start} > {stamp})")
        if l.labeler == "vibration":
            if not (0.0 <= l.probability <= 1.0 and math.isnan(l.dpw_lower)):
                fail(f"vibration label {l.class_name}: probability {l.probability}, dpw {l.dpw_lower}")
        elif l.labeler == "traction":
            if not (l.dpw_lower <= l.dpw_upper and math.isnan(l.probability)):
                fail(f"traction label {l.class_name}: bounds {l.dpw_lower} .. {l.dpw_upper}")
        else:
            fail(f"unknown labeler {l.labeler!r}")
        key = (l.labeler, l.class_name)
        by[key] = by.get(key, 0) + 1
    text = ", ".join(f"{lab} {c}: {n}" for (lab, c), n in sorted(by.items()))
    print(f"labels: {len(labels)} in time order ({text})")


def verify_run(path, png=None):
    counts, grids, poses, labels = {}, [], None, []
    for topic, schema, message, ros in decoded(path):
        counts[(topic, schema)] = counts.get((topic, schema), 0) + 1
        if schema == "foxglove_msgs/msg/Grid":
            grids.append((topic, ros))
        elif schema == "foxglove_msgs/msg/PosesInFrame":
            poses = ros
        elif schema == "terralearn_msgs/msg/ProprioLabel":
            labels.append((message.log_time, ros))
    check_labels(labels)
    if not grids:
        fail("no foxglove_msgs/msg/Grid messages")
    topic, g = grids[-1]
    names = [f.name for f in g.fields]
    rows = len(g.data) // g.row_stride
    print(f"last grid on {topic}: {g.column_count} x {rows} cells of {g.cell_size.x} m, fields {names}")
    for f in g.fields:
        if f.offset >= g.cell_stride:
            fail(f"field {f.name} offset {f.offset} beyond cell_stride {g.cell_stride}")
    if g.row_stride != g.column_count * g.cell_stride:
        fail("row_stride != column_count * cell_stride")
    if "dpw_conservative" in names:
        off = [f.offset for f in g.fields if f.name == "dpw_conservative"][0]
        vals = np.frombuffer(bytes(g.data), np.uint8).reshape(rows, g.column_count, g.cell_stride)
        dp = vals[:, :, off:off + 4].copy().view("<f4")[:, :, 0]
        known = dp[np.isfinite(dp)]
        print(f"  dpw_conservative: {known.size} cells known, range {known.min():.3f} .. {known.max():.3f}"
              if known.size else "  dpw_conservative: no known cell")
    if poses is None or not poses.poses:
        fail("no rover path (foxglove_msgs/msg/PosesInFrame)")
    print(f"path: {len(poses.poses)} poses in frame {poses.frame_id}")
    if png:
        render_grid(g, poses, png, labels)
    for (t, s), n in sorted(counts.items()):
        print(f"  {t} ({s}): {n}")


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "fixtures":
        fixtures(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "verify-log":
        verify_log(sys.argv[2], sys.argv[3])
    elif len(sys.argv) in (3, 4) and sys.argv[1] == "verify-run":
        verify_run(sys.argv[2], sys.argv[3] if len(sys.argv) == 4 else None)
    else:
        print(__doc__)
        sys.exit(2)
