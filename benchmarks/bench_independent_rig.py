"""Issue 11's goals on sessions of the independent check rig (``tests/independent_rig``): a
renderer and session writer that share no code with ``handle_app.core.synth``.

Run: ``.venv/bin/python benchmarks/bench_independent_rig.py [--out DIR] [--only NAME ...]
[--frame-sets N] [--handle-app EXE] [--json OUT]``

Renders the sessions into DIR (default: a temporary folder; existing sessions there are reused),
runs ``handle-app process`` on each (``--handle-app`` picks another checkout's processing) and
prints per session: markers seen cleanly by >= 2 cameras (elig), the share of them that some
output point lies within 5 mm of (recon%), of the wrist markers alone (wrist%), the share
labelled correctly (label%), wrong labels among all labels (wrong%), labels of markers fewer than
two cameras see (invis), the 3D error of correct labels (median, p95, mm), frame sets with a base
frame and the base frame's worst axis error (deg). Note the machine's load with the figures.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from independent_rig.evaluate import format_table, process_and_score
from independent_rig.session_writer import SCENARIOS, TRUTH_FILE, write_session


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, help="where the sessions are (rendered if missing)")
    ap.add_argument("--only", nargs="*", choices=sorted(SCENARIOS), help="scenarios to run")
    ap.add_argument("--frame-sets", type=int, help="frame sets per session (default: the scenario's)")
    ap.add_argument("--handle-app", default=str(Path(sys.executable).parent / "handle-app"))
    ap.add_argument("--json", type=Path, help="write the scores as JSON")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="independent-rig-") as tmp:
        out = args.out or Path(tmp)
        scores = []
        for name in args.only or list(SCENARIOS):
            scenario = SCENARIOS[name]
            if args.frame_sets:
                scenario = dataclasses.replace(scenario, frame_sets=args.frame_sets)
            folder = out / name
            if not (folder / TRUTH_FILE).exists():
                write_session(out, scenario)
            scores.append(process_and_score(folder, args.handle_app))
            print(format_table(scores[-1:]).splitlines()[1], flush=True)
        print(f"\nload {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; processing: {args.handle_app}")
        print(format_table(scores))
        for s in scores:
            print(f"{s.session}: exit {s.exit_code}, {s.seconds} s; problems {s.problems}")
            print(
                f"  not reconstructed (eligible markers without a point within 5 mm): {s.not_reconstructed}"
            )
        if args.json:
            args.json.write_text(json.dumps([dataclasses.asdict(s) for s in scores], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
