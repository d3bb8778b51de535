"""Runs ``handle-app process`` on independent-rig sessions and scores its ``output/*.xml``
against the rig's own ground truth (``independent_truth.json``), read with lxml per the format.

Run: ``PYTHONPATH=tests .venv/bin/python -m independent_rig.evaluate SESSIONS_DIR [--handle-app EXE]
[--json OUT]``. ``--handle-app`` picks the processing to measure (another worktree's ``.venv``).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

from independent_rig.hand import FINGER_MARKER_DIAMETER, WRIST_MARKER_DIAMETER
from independent_rig.rig import Sensor, thesis_rig
from independent_rig.session_writer import COLORS, TRUTH_FILE, WRIST_COLOR

CLEAN = 0.9  # share of a marker's projected samples in front: seen cleanly by that camera
SEEN_AT_ALL = 0.25  # below this in all but one camera: not visible, must not be labelled
WRONG_MM = 5.0


@dataclass
class SessionScore:
    """The issue's goal figures for one session (shares in percent, errors in mm)."""

    session: str
    exit_code: int
    seconds: float
    frame_sets: int
    eligible: int = 0  # markers seen cleanly by >= 2 cameras, summed over frame sets
    labelled_pct: float = 0.0  # of eligible: labelled within 5 mm of the truth (correctly)
    any_label_pct: float = 0.0  # of eligible: carrying its label at all
    reconstructed_pct: float = 0.0  # of eligible: some output point (labelled or not) within 5 mm
    wrist_reconstructed_pct: float = 0.0
    labels: int = 0
    wrong_pct: float = 0.0  # of all labels: farther than 5 mm from the true marker of that label
    labelled_invisible: int = 0
    error_median_mm: float = float("nan")
    error_p95_mm: float = float("nan")
    base_frame_found: int = 0
    base_frame_axis_err_deg: float = float("nan")  # median of the worst axis angle
    problems: dict[str, int] = field(default_factory=dict)
    not_reconstructed: dict[str, int] = field(default_factory=dict)  # eligible markers without a point
    stderr_tail: str = ""


def _xyz(el: etree._Element, scale: float) -> np.ndarray:
    return np.array([float(el.findtext(a) or "nan") for a in "xyz"]) / scale


def read_output(path: Path) -> dict:
    """One output/NNNNNN.xml: labels {(finger, joint): xyz mm}, unassigned points, base frame."""
    root = etree.parse(str(path)).getroot()
    scale = float(root.findtext("scale_factor") or "1")
    labels = {}
    unassigned = []
    markers = root.find("markers")
    if markers is not None:
        for m in markers:
            if m.tag == "marker":
                labels[(m.get("finger"), m.get("joint"))] = _xyz(m, scale)
            elif m.tag == "unassigned":
                unassigned.append(_xyz(m, scale))
    base = None
    bf = root.find("base_frame")
    origin = bf.find("origin") if bf is not None else None
    if bf is not None and origin is not None:
        base = {"origin": _xyz(origin, scale)}
        for axis in ("x_axis", "y_axis", "z_axis"):
            el = bf.find(axis)
            if el is not None and el.find("x") is not None:
                base[axis] = np.array([float(el.findtext(a) or "nan") for a in "xyz"])
    problems = [p.text or "" for p in root.iter("problem")]
    return {"labels": labels, "unassigned": unassigned, "base": base, "problems": problems}


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    c = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def _problem_kind(text: str) -> str:
    """A problem message with its numbers blanked, to count kinds."""
    return re.sub(r"-?\d+(\.\d+)?", "#", text)[:160]


def separable_cameras(markers: list[dict], sensor: Sensor) -> list[list[bool]]:
    """Per marker and camera: seen cleanly and its image disc at least 1 px apart from every other
    marker of its colour (so a region of its own, no split needed)."""
    rig = thesis_rig(sensor)
    colors = [WRIST_COLOR if m["finger"] == "wrist" else COLORS[m["finger"]] for m in markers]
    radii = np.array(
        [WRIST_MARKER_DIAMETER if m["finger"] == "wrist" else FINGER_MARKER_DIAMETER for m in markers]
    )
    xyz = np.array([m["xyz"] for m in markers])
    out = [[False] * 3 for _ in markers]
    for c, cam in enumerate(rig.cameras):
        pc = cam.to_cam(xyz)
        uv = cam.project(pc)
        r_px = cam.K[0, 0] * radii / 2.0 / pc[:, 2]
        for i, m in enumerate(markers):
            if not (m["in_image"][c] and m["unoccluded"][c] >= CLEAN):
                continue
            apart = all(
                np.linalg.norm(uv[i] - uv[j]) > r_px[i] + r_px[j] + 1.0
                for j in range(len(markers))
                if j != i and colors[j] == colors[i]
            )
            out[i][c] = apart
    return out


def score(session: Path, exit_code: int, seconds: float, stderr: str) -> SessionScore:
    truth = json.loads((session / TRUTH_FILE).read_text())
    frames = truth["frames"]
    sc = SessionScore(session.name, exit_code, round(seconds, 1), len(frames), stderr_tail=stderr[-600:])
    errors: list[float] = []
    labelled = any_label = recon = wrist_elig = wrist_recon = wrong = 0
    axis_errs: list[float] = []
    problems: Counter[str] = Counter()
    missed: Counter[str] = Counter()
    sensor = Sensor(truth["scenario"]["sensor"])
    for fr in frames:
        separable = separable_cameras(fr["markers"], sensor)
        out_path = session / "output" / f"{fr['index']:06d}.xml"
        if out_path.exists():
            out = read_output(out_path)
        else:  # its markers still count as eligible and missed
            problems["(no output file)"] += 1
            out = {"labels": {}, "unassigned": [], "base": None, "problems": []}
        for p in out["problems"]:
            problems[_problem_kind(p)] += 1
        points = list(out["labels"].values()) + out["unassigned"]
        truth_by_label = {(m["finger"], m["joint"]): m for m in fr["markers"]}
        for k, m in enumerate(fr["markers"]):
            clean = sum(1 for u, ii in zip(m["unoccluded"], m["in_image"], strict=True) if ii and u >= CLEAN)
            if clean < 2:
                continue
            sc.eligible += 1
            true = np.array(m["xyz"])
            got = out["labels"].get((m["finger"], m["joint"]))
            if got is not None:
                any_label += 1
                if np.linalg.norm(got - true) <= WRONG_MM:
                    labelled += 1
            near = any(np.linalg.norm(p - true) <= WRONG_MM for p in points)
            recon += near
            if not near:
                apart = [c + 1 for c in range(3) if separable[k][c]]
                why = "apart in cams " + "".join(map(str, apart)) if len(apart) >= 2 else "touches its colour"
                missed[f"{m['finger']}.{m['joint']} ({why})"] += 1
            if m["finger"] == "wrist":
                wrist_elig += 1
                wrist_recon += near
        for label, got in out["labels"].items():
            sc.labels += 1
            m = truth_by_label.get(label)
            if m is None:
                wrong += 1
                continue
            err = float(np.linalg.norm(got - np.array(m["xyz"])))
            seen = sum(
                1 for u, ii in zip(m["unoccluded"], m["in_image"], strict=True) if ii and u >= SEEN_AT_ALL
            )
            if seen < 2:
                sc.labelled_invisible += 1
            if err > WRONG_MM:
                wrong += 1
            else:
                errors.append(err)
        if out["base"] is not None:
            sc.base_frame_found += 1
            tb = fr["base_frame"]
            errs = [
                _angle(out["base"][a], np.array(tb[a]))
                for a in ("x_axis", "y_axis", "z_axis")
                if a in out["base"]
            ]
            if errs:
                axis_errs.append(max(errs))
    pct = lambda n, d: round(100.0 * n / d, 1) if d else float("nan")  # noqa: E731
    sc.labelled_pct = pct(labelled, sc.eligible)
    sc.any_label_pct = pct(any_label, sc.eligible)
    sc.reconstructed_pct = pct(recon, sc.eligible)
    sc.wrist_reconstructed_pct = pct(wrist_recon, wrist_elig)
    sc.wrong_pct = pct(wrong, sc.labels) if sc.labels else 0.0
    if errors:
        sc.error_median_mm = round(float(np.median(errors)), 3)
        sc.error_p95_mm = round(float(np.percentile(errors, 95)), 3)
    if axis_errs:
        sc.base_frame_axis_err_deg = round(float(np.median(axis_errs)), 2)
    sc.problems = dict(problems.most_common(8))
    sc.not_reconstructed = dict(missed.most_common(8))
    return sc


def process_and_score(session: Path, handle_app: str = "handle-app", timeout: float = 1200.0) -> SessionScore:
    """Run processing on one session (output removed first, so a crash scores nothing) and score it."""
    shutil.rmtree(session / "output", ignore_errors=True)
    t0 = time.monotonic()
    proc = subprocess.run(
        [handle_app, "process", "--overwrite", str(session)],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    seconds = time.monotonic() - t0
    return score(session, proc.returncode, seconds, proc.stderr + proc.stdout[-300:])


_COLUMNS = (
    ("rc", "exit_code"),
    ("elig", "eligible"),
    ("recon%", "reconstructed_pct"),
    ("wrist%", "wrist_reconstructed_pct"),
    ("label%", "labelled_pct"),
    ("wrong%", "wrong_pct"),
    ("invis", "labelled_invisible"),
    ("med mm", "error_median_mm"),
    ("p95 mm", "error_p95_mm"),
    ("base", "base_frame_found"),
    ("ax deg", "base_frame_axis_err_deg"),
)


def format_table(scores: list[SessionScore]) -> str:
    """A header and one row per session of the scores' columns."""
    rows = [f"{'session':34} " + " ".join(f"{h:>6}" for h, _ in _COLUMNS)]
    for s in scores:
        cells = [str(getattr(s, attr)) for _, attr in _COLUMNS]
        cells[9] += f"/{s.frame_sets}"
        rows.append(f"{s.session:34} " + " ".join(f"{c:>6}" for c in cells))
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("sessions", type=Path, help="folder of independent-rig sessions")
    ap.add_argument("--handle-app", default=str(Path(sys.executable).parent / "handle-app"))
    ap.add_argument("--json", type=Path, help="write the scores here")
    ap.add_argument("--only", nargs="*", help="session names")
    args = ap.parse_args(argv)
    sessions = sorted(p.parent for p in args.sessions.glob(f"*/{TRUTH_FILE}"))
    if args.only:
        sessions = [s for s in sessions if s.name in args.only]
    scores = []
    for s in sessions:
        scores.append(process_and_score(s, args.handle_app))
        print(format_table(scores[-1:]).splitlines()[1], flush=True)
    print(format_table(scores))
    for s in scores:
        print(f"\n{s.session}: problems {s.problems}\n  not reconstructed {s.not_reconstructed}")
    if args.json:
        args.json.write_text(json.dumps([asdict(s) for s in scores], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
