#!/usr/bin/env python3
"""Plots one run folder of the glocal evaluation.

Usage: python3 plot_run.py RUN_DIR

Reads timeseries.csv, trajectory.csv, world_topdown.pgm and world_topdown.json from RUN_DIR
and writes there:
  coverage.png      coverage (paper metric: observed / box volume) and reachable coverage
                    (observed reachable / reachable voxels) in percent over sim time
  map_topdown.png   the world slice at the start height with the true and the estimated
                    (odometry) trajectory, axes in metres, equal aspect

Exits 1 with a message naming the file when an input is missing or malformed.
"""

import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)


class InputError(Exception):
    pass


def require(path):
    if not os.path.isfile(path):
        raise InputError(f"missing input file: {path}")
    return path


def read_columns(path, columns):
    """Columns of a CSV file (by header name) as lists of floats."""
    with open(require(path), newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in columns if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(f"{path}: missing column(s) {', '.join(missing)}")
        data = {c: [] for c in columns}
        for line, row in enumerate(reader, start=2):
            try:
                for c in columns:
                    data[c].append(float(row[c]))
            except (TypeError, ValueError):
                raise InputError(f"{path} line {line}: column '{c}' is not a number")
    return data


def read_pgm(path):
    """A binary (P5) 8-bit PGM as (width, height, rows of pixel values, top row first)."""
    with open(require(path), "rb") as f:
        data = f.read()
    tokens = []
    pos = 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            while pos < len(data) and data[pos:pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        if start == pos:
            raise InputError(f"{path}: truncated PGM header")
        tokens.append(data[start:pos])
    pos += 1  # the single whitespace after maxval
    if tokens[0] != b"P5":
        raise InputError(f"{path}: not a binary PGM (P5)")
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise InputError(f"{path}: malformed PGM header")
    if maxval != 255:
        raise InputError(f"{path}: maxval {maxval}, expected 255")
    pixels = data[pos:pos + width * height]
    if len(pixels) != width * height:
        raise InputError(f"{path}: {len(pixels)} pixel bytes, expected {width * height}")
    rows = [list(pixels[r * width:(r + 1) * width]) for r in range(height)]
    return width, height, rows


def read_json(path, keys):
    with open(require(path)) as f:
        try:
            meta = json.load(f)
        except json.JSONDecodeError as e:
            raise InputError(f"{path}: not valid JSON ({e})")
    missing = [k for k in keys if k not in meta]
    if missing:
        raise InputError(f"{path}: missing key(s) {', '.join(missing)}")
    return meta


def plot_coverage(series, out_path):
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(series["t_s"], series["coverage_percent"], label="coverage (of the task box)")
    ax.plot(series["t_s"], series["coverage_reachable_percent"],
            label="reachable coverage (of the reachable free space)")
    ax.set_xlabel("sim time [s]")
    ax.set_ylabel("coverage [%]")
    ax.set_ylim(0, 105)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    fig.tight_layout()
    fig.savefig(out_path, dpi=120)
    plt.close(fig)


def plot_map(image, meta, trajectory, out_path):
    width, height, rows = image
    if (width, height) != (meta["width"], meta["height"]):
        raise InputError(f"image is {width} x {height} but the JSON says "
                         f"{meta['width']} x {meta['height']}")
    x0, y0 = meta["origin_xy"]
    res = meta["resolution_m"]
    extent = [x0, x0 + width * res, y0, y0 + height * res]
    fig, ax = plt.subplots(figsize=(7, 7 * max(0.3, min(3.0, height / max(width, 1)))))
    # Row 0 of the PGM is the largest y, which is what origin="upper" draws at the top.
    ax.imshow(rows, cmap="gray", vmin=0, vmax=255, origin="upper", extent=extent,
              interpolation="nearest")
    ax.plot(trajectory["x_true"], trajectory["y_true"], color="tab:blue", lw=1.2,
            label="true trajectory")
    ax.plot(trajectory["x_est"], trajectory["y_est"], color="tab:red", lw=1.0, ls="--",
            label="estimate (odometry)")
    if trajectory["x_true"]:
        ax.plot(trajectory["x_true"][0], trajectory["y_true"][0], "o", color="tab:green",
                label="start")
    z_lo, z_hi = meta.get("z_range_m", [float("nan"), float("nan")])
    ax.set_title(f"world at z in [{z_lo:.2f}, {z_hi:.2f}] m: white reachable, black wall")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    # Below the axes, so it never hides a part of the map.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=3, fontsize="small")
    fig.tight_layout()
    fig.savefig(out_path, dpi=120)
    plt.close(fig)


def main(argv):
    if len(argv) != 2:
        print("usage: plot_run.py RUN_DIR", file=sys.stderr)
        return 2
    run_dir = argv[1]
    try:
        if not os.path.isdir(run_dir):
            raise InputError(f"run folder not found: {run_dir}")
        # Read everything first so a missing input leaves no partial output.
        series = read_columns(os.path.join(run_dir, "timeseries.csv"),
                              ["t_s", "coverage_percent", "coverage_reachable_percent"])
        trajectory = read_columns(os.path.join(run_dir, "trajectory.csv"),
                                  ["x_true", "y_true", "x_est", "y_est"])
        image = read_pgm(os.path.join(run_dir, "world_topdown.pgm"))
        meta = read_json(os.path.join(run_dir, "world_topdown.json"),
                         ["origin_xy", "resolution_m", "width", "height"])
        plot_coverage(series, os.path.join(run_dir, "coverage.png"))
        plot_map(image, meta, trajectory, os.path.join(run_dir, "map_topdown.png"))
    except InputError as e:
        print(f"plot_run.py: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
