"""Benchmark: time to build the Rerun replay of a 3 s trial (target ≤ 1 s).

Runs one 3 s trial with its MCAP log (not timed), then, ``--repeat`` times: read the
log (``read_trial_recording``), build the recording (geometry, body-transform columns,
markers, plots, blueprint) and save it as .rrd. Prints the medians and, with
``--write``, the table to ``experiments/replay/README.md``.

    python experiments/bench_replay.py --repeat 7 --write
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
README = HERE / "replay" / "README.md"
COMMAND = "python experiments/bench_replay.py --repeat 7 --write"
TARGET_S = 1.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--controller", default="default", choices=("default", "vertical_motion"))
    ap.add_argument("--robot", default="valkyrie_scale", help="e.g. talos (mesh geoms)")
    ap.add_argument("--write", action="store_true", help=f"write {README.relative_to(HERE.parent)}")
    args = ap.parse_args()

    t0 = time.perf_counter()
    from vhip_wbc.recording.rerun_replay import build_replay, load_replay_trials
    from vhip_wbc.trial import run_scenario_mapping

    import_s = time.perf_counter() - t0
    mapping = {
        "robot": args.robot, "motion": "standing", "controller": {"type": args.controller},
        "duration_s": 3.0,
        "push": {"direction_deg": 0, "normalized_impulse": 0.25, "duration_s": 0.15,
                 "start_s": 1.0},
    }
    with tempfile.TemporaryDirectory() as tmp:
        result = run_scenario_mapping(mapping, out_dir=Path(tmp), log=True)
        log_path = Path(result["mcap"])
        ticks = result["ticks"]
        size_mb = log_path.stat().st_size / 1e6
        rows = {"read": [], "build": [], "save": [], "total": []}
        rrd_mb = 0.0
        for k in range(args.repeat):
            out = Path(tmp) / f"r{k}.rrd"
            a = time.perf_counter()
            trials = load_replay_trials([log_path])
            b = time.perf_counter()
            rec, blueprint = build_replay(trials, recording_id=f"bench-{k}")
            c = time.perf_counter()
            rec.save(out, default_blueprint=blueprint)
            rec.flush()
            rec.disconnect()
            d = time.perf_counter()
            rows["read"].append(b - a)
            rows["build"].append(c - b)
            rows["save"].append(d - c)
            rows["total"].append(d - a)
            rrd_mb = out.stat().st_size / 1e6
    med = {k: statistics.median(v) for k, v in rows.items()}
    lo = {k: min(v) for k, v in rows.items()}
    hi = {k: max(v) for k, v in rows.items()}
    lines = [
        f"trial: valkyrie_scale {args.controller}, 3 s, {ticks} ticks, push i=0.25 m/s from behind;"
        f" log {size_mb:.2f} MB, .rrd {rrd_mb:.2f} MB",
        f"first import of vhip_wbc.recording.rerun_replay + trial: {import_s:.2f} s (not counted)",
        "",
        "| step | median [s] | min [s] | max [s] |",
        "|---|---|---|---|",
    ]
    names = {"read": "read MCAP log (read_trial_recording)",
             "build": "build recording (geometry, send_columns, blueprint)",
             "save": "save .rrd (flush to file)", "total": "**total**"}
    for k, label in names.items():
        lines.append(f"| {label} | {med[k]:.3f} | {lo[k]:.3f} | {hi[k]:.3f} |")
    verdict = "meets" if med["total"] <= TARGET_S else "misses"
    lines += ["", f"median total {med['total']:.3f} s over {args.repeat} runs: {verdict} the "
              f"≤ {TARGET_S:.0f} s target."]
    text = "\n".join(lines)
    print(text)
    if args.write:
        README.parent.mkdir(parents=True, exist_ok=True)
        README.write_text(
            "# Replay build time\n\n"
            "Time to turn the MCAP log of a 3 s trial into a Rerun recording saved as .rrd\n"
            "(`vhip-wbc replay RUN.mcap --save OUT.rrd` minus interpreter start-up), median of\n"
            "several runs on the same log.\n\n"
            f"Command: `{COMMAND}`\n\n"
            f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
            f"Python {platform.python_version()}, other jobs running concurrently.\n\n"
            + text + "\n\n"
            "Fewer than 1500 ticks: the trial loop ends a trial once its outcome is certain.\n"
            "The build itself (one `send_columns` per entity) is a small part; most of the\n"
            "time is decoding the log's protobuf messages.\n\n"
            "## Screenshot\n\n"
            "`docs/replay.png` (default and vertical motion, i = 0.25 m/s from behind) was\n"
            "taken headless with Xvfb and Mesa's lavapipe Vulkan driver (the GL fallback,\n"
            "llvmpipe, lacks the R32Float render target the viewer needs):\n\n"
            "```\n"
            "apt-get install -y xvfb mesa-vulkan-drivers\n"
            "vhip-wbc replay runs/*default_0deg_0.250*.mcap runs/*vertical_motion_0deg_0.250*.mcap \\\n"
            "    --save runs/cmp.rrd\n"
            "VK_ICD_FILENAMES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json \\\n"
            "  xvfb-run -a -s '-screen 0 1920x1080x24' \\\n"
            "  rerun runs/cmp.rrd --renderer vulkan --window-size 1600x1000 --screenshot-to shot.png\n"
            "```\n\n"
            "The viewer writes 3200×2000 (scale factor 2); the committed PNG is downscaled to\n"
            "1600×1000.\n"
        )
        print(f"wrote {README}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
