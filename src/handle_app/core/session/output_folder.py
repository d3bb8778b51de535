"""What ``SESSION/output/`` holds besides the results, and what a killed run left.

handle-app writes ``output/NNNNNN.xml`` (one per frame set), ``output/manifest.json``
(which calibration, thresholds and hand dimensions the results were made with) and the
results index's cache ``output/.results-index.npz``. Every other entry there is someone
else's (notes, plots): never deleted, never replaced.

A run stages its results in ``SESSION/.output-partial-*`` and swaps the old output out
through ``SESSION/.output-old-*``; a run killed on the way leaves those behind. The
next run removes them (restoring an old output that was moved aside but not replaced),
and ``Session.check`` reports them.

The manifest::

    {"format": "handle-app-output-manifest", "version": 1,
     "runs": [{"inputs": {"p1_stereo.xml": "sha256 hex", ...}, "frames": [[0, 59]]}]}

``inputs`` are the SHA-256 of calibration.xml and every file it names; ``frames`` the
frame-set ranges (both ends included) whose results that run wrote and that no later
run replaced.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from handle_app.core import files
from handle_app.core.errors import SessionFormatError
from handle_app.core.session.output import OUTPUT_FOLDER
from handle_app.core.session.xmlio import MAX_XML_BYTES, write_bytes_atomic

MANIFEST_FILE = "manifest.json"
MANIFEST_FORMAT = "handle-app-output-manifest"
RESULTS_INDEX_FILE = ".results-index.npz"
RESULTS_INDEX_TEMPORARY = ".results-index-"
PARTIAL_PREFIX = ".output-partial-"
OLD_PREFIX = ".output-old-"
MAX_FRAME_SETS = 100_000_000
_RESULT_NAME = re.compile(r"\d{6,}\.xml", re.ASCII)


def is_result_name(name: str) -> bool:
    """``000012.xml``: a name processing writes."""
    return bool(_RESULT_NAME.fullmatch(name))


def result_files(output: Path) -> list[Path]:
    """The results (files ``NNNNNN.xml``) in the ``output/`` folder ``output``, sorted; none
    where there is no such folder."""
    output = Path(output)
    if not output.is_dir():
        return []
    return sorted(p for p in output.iterdir() if is_result_name(p.name) and p.is_file())


def result_count(output: Path) -> int:
    """How many results the ``output/`` folder ``output`` holds (0 where there is none)."""
    return len(result_files(output))


def is_tool_file(name: str) -> bool:
    """A file handle-app writes into ``output/``: a result, the manifest, the results
    index's cache or its temporary file (:mod:`handle_app.core.pipeline.results_index`)."""
    if is_result_name(name) or name in (MANIFEST_FILE, RESULTS_INDEX_FILE):
        return True
    return name.startswith(RESULTS_INDEX_TEMPORARY) and name.endswith(".tmp")


def foreign_entries(output: Path) -> list[str]:
    """Names in ``output`` that handle-app did not write (sorted; folders end in ``/``)."""
    if not output.is_dir():
        return []
    names = []
    for entry in output.iterdir():
        if entry.is_dir() or entry.is_symlink() or not is_tool_file(entry.name):
            names.append(entry.name + ("/" if entry.is_dir() else ""))
    return sorted(names)


def leftovers(session: Path) -> list[Path]:
    """Staging folders a killed run left in ``session``."""
    return sorted(p for p in Path(session).iterdir() if p.name.startswith((PARTIAL_PREFIX, OLD_PREFIX)))


def listing(names: list[str]) -> str:
    """``a, b, c and 4 more``: the first three of ``names``."""
    shown = ", ".join(names[:3])
    return shown + (f" and {len(names) - 3} more" if len(names) > 3 else "")


@dataclass(frozen=True)
class LeftoverPlan:
    """What a run does with one folder a killed run left (:func:`clean_leftovers`).

    Attributes:
        leftover: the folder (``SESSION/.output-partial-*`` or ``.output-old-*``).
        restores_output: it holds the old output a killed run moved aside and the session
            has no ``output/``: the old output is moved back.
        foreign: what in it handle-app did not write (the folder is then kept); a link or
            a file in the leftover's place is kept too.
    """

    leftover: Path
    restores_output: bool
    foreign: list[str]

    @classmethod
    def of(cls, leftover: Path) -> LeftoverPlan:
        """The plan for ``leftover`` as the session is now."""
        if leftover.is_symlink() or not leftover.is_dir():
            return cls(leftover, restores_output=False, foreign=[leftover.name])
        moved_aside = leftover / OUTPUT_FOLDER
        if not moved_aside.is_dir() or moved_aside.is_symlink():
            return cls(leftover, restores_output=False, foreign=foreign_entries(leftover))
        restores = leftover.name.startswith(OLD_PREFIX) and not (leftover.parent / OUTPUT_FOLDER).exists()
        beside = sorted(p.name + ("/" if p.is_dir() else "") for p in leftover.iterdir() if p != moved_aside)
        return cls(
            leftover,
            restores_output=restores,
            foreign=beside if restores else foreign_entries(moved_aside) + beside,
        )

    def foretold(self) -> str:
        """What the next run will do with the leftover (``handle-app check``)."""
        return self._told("the next run", "moves", "keeps", "removes it (or delete it yourself)")

    def done(self) -> str:
        """What the run did with the leftover (its report)."""
        return f"{self.leftover.name}: " + self._told("this run", "moved", "kept", "removed it")

    def _told(self, who: str, move: str, keep: str, removed: str) -> str:
        actions = [f"{move} the old {OUTPUT_FOLDER}/ it held back into place"] if self.restores_output else []
        if self.foreign:
            actions.append(
                f"{keep} the folder: it holds files handle-app did not write ({listing(self.foreign)}); "
                "move them out, then delete it"
            )
        else:
            actions.append(removed)
        return f"left by a processing run that was killed; {who} " + " and ".join(actions)


def clean_leftovers(session: Path) -> list[str]:
    """Remove what a killed run left; an old output that was moved aside and not replaced
    is moved back. Only folders holding nothing but handle-app's files are removed.

    Returns:
        What was done with each leftover (:meth:`LeftoverPlan.done`), for the run's report.
    """
    done: list[str] = []
    for leftover in leftovers(session):
        plan = LeftoverPlan.of(leftover)
        if plan.restores_output:
            (leftover / OUTPUT_FOLDER).rename(Path(session) / OUTPUT_FOLDER)
        if not plan.foreign:
            shutil.rmtree(leftover)
        done.append(plan.done())
    return done


# the manifest -------------------------------------------------------------------------


def input_digests(session: Path, names: list[str]) -> dict[str, str]:
    """``name`` -> SHA-256 (hex) of each of the session's files ``names``."""
    digests = {}
    for name in names:
        try:
            data = files.read_regular_file(Path(session) / name, limit=MAX_XML_BYTES)
        except files.FileReadError:
            data = b""
        digests[name] = hashlib.sha256(data).hexdigest()
    return digests


def _ranges(frames: list[int]) -> list[list[int]]:
    ranges: list[list[int]] = []
    for index in sorted(set(frames)):
        if ranges and index == ranges[-1][1] + 1:
            ranges[-1][1] = index
        else:
            ranges.append([index, index])
    return ranges


@dataclass
class ManifestRun:
    """The results of one run still in ``output/``: its inputs' digests, its frame sets."""

    inputs: dict[str, str]
    frames: list[int] = field(default_factory=list)


@dataclass
class OutputManifest:
    """``output/manifest.json``: which inputs made which results."""

    runs: list[ManifestRun] = field(default_factory=list)

    def record(self, inputs: dict[str, str], frames: list[int], *, replace_all: bool) -> None:
        """Add a run that wrote ``frames`` (all results replaced when ``replace_all``)."""
        written = set(frames)
        runs = [] if replace_all else self.runs
        for run in runs:
            run.frames = [f for f in run.frames if f not in written]
        merged = next((r for r in runs if r.inputs == inputs), None)
        if merged is not None:
            merged.frames = sorted(set(merged.frames) | written)
        else:
            runs.append(ManifestRun(dict(inputs), sorted(written)))
        self.runs = [r for r in runs if r.frames]

    def stale_frames(self, inputs: dict[str, str]) -> list[int]:
        """Frame sets whose results were made with other inputs than ``inputs``."""
        return sorted(f for r in self.runs if r.inputs != inputs for f in r.frames)

    def changed_files(self, inputs: dict[str, str]) -> list[str]:
        """The input files that differ from those of some run's results."""
        changed = {
            name
            for r in self.runs
            for name in set(r.inputs) | set(inputs)
            if r.inputs.get(name) != inputs.get(name)
        }
        return sorted(changed)

    def to_bytes(self) -> bytes:
        """The manifest's JSON."""
        runs = [{"inputs": r.inputs, "frames": _ranges(r.frames)} for r in self.runs]
        return (json.dumps({"format": MANIFEST_FORMAT, "version": 1, "runs": runs}, indent=1) + "\n").encode()


def read_manifest(output: Path) -> OutputManifest | None:
    """``output/manifest.json``, or None where there is none (results of an older version).

    Raises:
        SessionFormatError: it is there but not a manifest.
    """
    path = Path(output) / MANIFEST_FILE
    label = f"{OUTPUT_FOLDER}/{MANIFEST_FILE}"
    try:
        data = files.read_regular_file(path, limit=MAX_XML_BYTES)
    except files.FileReadError as problem:
        if problem.missing:
            return None
        raise SessionFormatError(label, problem.problem) from None
    try:
        document = json.loads(data)
        if document.get("format") != MANIFEST_FORMAT:
            raise ValueError("not a handle-app output manifest")
        runs = []
        for run in document["runs"]:
            inputs = {str(k): str(v) for k, v in dict(run["inputs"]).items()}
            spans = [(int(first), int(last)) for first, last in run["frames"]]
            if any(not 0 <= first <= last < first + MAX_FRAME_SETS for first, last in spans):
                raise ValueError("a frame range is not FIRST <= LAST")
            frames = [i for first, last in spans for i in range(first, last + 1)]
            runs.append(ManifestRun(inputs, frames))
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise SessionFormatError(
            label, f"is not a readable manifest ({exc}); process the session again with --overwrite"
        ) from None
    return OutputManifest(runs)


def write_manifest(output: Path, manifest: OutputManifest, *, durable: bool = True) -> None:
    """Write ``output/manifest.json`` (atomically where ``durable``)."""
    path = Path(output) / MANIFEST_FILE
    if durable:
        write_bytes_atomic(path, manifest.to_bytes())
    else:
        path.write_bytes(manifest.to_bytes())
