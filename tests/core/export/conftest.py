"""Helpers of the export tests (the processed sample they share is in ``tests/conftest.py``)."""

from __future__ import annotations

from collections.abc import Iterable

from handle_app.core.session import LabelledPoint, Session


def hide(
    session: Session,
    frames: Iterable[int],
    finger: str,
    joint: str | None = None,
    *,
    markers: bool = True,
    centres: bool = True,
) -> None:
    """Rewrite the outputs of ``frames`` without ``finger``'s ``joint`` (the whole finger, its DH
    chain too, when ``joint`` is None): its marker and/or joint centre, as an occlusion would."""
    for frame in frames:
        config = session.read_output(frame)
        assert config is not None

        def kept(point: LabelledPoint) -> bool:
            return not (point.finger == finger and joint in (None, point.name))

        if markers:
            config.markers = [m for m in config.markers if kept(m)]
        if centres:
            config.joint_centres = [j for j in config.joint_centres if kept(j)]
        if joint is None:
            config.chains = {f: c for f, c in config.chains.items() if f.value != finger}
        session.write_output(config)
