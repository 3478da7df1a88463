#!/usr/bin/env python3
"""Plots an experiment: mean and standard deviation of coverage per (mission, drift) group.

Usage: python3 plot_experiment.py EXPERIMENT_DIR

Reads EXPERIMENT_DIR/runs.csv (columns used: mission, drift, run_dir; others are ignored;
run_dir is relative to EXPERIMENT_DIR unless absolute) and each run's timeseries.csv, and
writes EXPERIMENT_DIR/coverage_mean_std.png: per group the mean +- std (population) band of
coverage_reachable_percent, and of the paper's coverage_percent, over sim time. Runs are
aligned on the 1 s grid of their rows; a run that ended early holds its last value. A run
without a readable timeseries.csv is skipped with a warning. Exits 1 if runs.csv is missing
or malformed or no run has data.
"""

import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


class InputError(Exception):
    pass


def read_runs(path):
    if not os.path.isfile(path):
        raise InputError(f"missing input file: {path}")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in ("mission", "drift", "run_dir") if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(f"{path}: missing column(s) {', '.join(missing)}")
        return list(reader)


def read_series(path):
    """{second: (coverage_reachable_percent, coverage_percent)} of one run."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        series = {}
        for line, row in enumerate(reader, start=2):
            try:
                t = int(round(float(row["t_s"])))
                series[t] = (float(row["coverage_reachable_percent"]),
                             float(row["coverage_percent"]))
            except (KeyError, TypeError, ValueError):
                raise InputError(f"{path} line {line}: malformed row")
    if not series:
        raise InputError(f"{path}: no rows")
    return series


def align(series, horizon):
    """Values at t = 0 .. horizon s; before the first row: NaN, after the last: held."""
    out = []
    last = None
    for t in range(horizon + 1):
        if t in series:
            last = series[t]
        out.append(last if last is not None else (math.nan, math.nan))
    return out


def mean_std(values):
    finite = [v for v in values if not math.isnan(v)]
    if not finite:
        return math.nan, math.nan
    mean = sum(finite) / len(finite)
    return mean, math.sqrt(sum((v - mean) ** 2 for v in finite) / len(finite))


def main(argv):
    if len(argv) != 2:
        print("usage: plot_experiment.py EXPERIMENT_DIR", file=sys.stderr)
        return 2
    exp_dir = argv[1]
    try:
        runs = read_runs(os.path.join(exp_dir, "runs.csv"))
        groups = {}  # (mission, drift) -> list of series, in runs.csv order
        for run in runs:
            run_dir = run["run_dir"]
            if not os.path.isabs(run_dir):
                run_dir = os.path.join(exp_dir, run_dir)
            path = os.path.join(run_dir, "timeseries.csv")
            try:
                if not os.path.isfile(path):
                    raise InputError(f"missing input file: {path}")
                series = read_series(path)
            except InputError as e:
                print(f"plot_experiment.py: warning: skipping run {run.get('id', '?')}: {e}",
                      file=sys.stderr)
                continue
            groups.setdefault((run["mission"], run["drift"]), []).append(series)
        if not groups:
            raise InputError(f"no run listed in {os.path.join(exp_dir, 'runs.csv')} has data")

        horizon = max(max(s) for members in groups.values() for s in members)
        times = list(range(horizon + 1))
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharex=True)
        for (mission, drift), members in groups.items():
            aligned = [align(s, horizon) for s in members]
            for panel, ax in enumerate(axes):
                stats = [mean_std([a[t][panel] for a in aligned]) for t in times]
                mean = [m for m, _ in stats]
                std = [s for _, s in stats]
                line, = ax.plot(times, mean, label=f"{mission} / {drift} (n={len(members)})")
                ax.fill_between(times, [m - s for m, s in zip(mean, std)],
                                [m + s for m, s in zip(mean, std)], color=line.get_color(),
                                alpha=0.2, linewidth=0)
        axes[0].set_title("reachable coverage (of the reachable free space)")
        axes[1].set_title("coverage (of the task box, the paper's metric)")
        for ax in axes:
            ax.set_xlabel("sim time [s]")
            ax.set_ylabel("coverage [%], mean \u00b1 std")
            ax.set_ylim(0, 105)
            ax.grid(True, alpha=0.3)
        axes[0].legend(loc="lower right", fontsize="small")
        fig.suptitle("coverage per mission / drift; runs that ended early hold their last value")
        fig.tight_layout()
        fig.savefig(os.path.join(exp_dir, "coverage_mean_std.png"), dpi=120)
        plt.close(fig)
    except InputError as e:
        print(f"plot_experiment.py: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
