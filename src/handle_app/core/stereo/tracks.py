"""One marker from the matches of all three pairs: the blobs each camera saw of it.

Every match of a pair joins a blob of one camera to a blob of another. A marker the
three cameras see is matched by up to three pairs, each sharing a blob with the
others; a marker two cameras see, by one. The matches are joined into tracks,
cheapest first (Kruskal's order), each joining two tracks only where no camera would
then hold two different blobs of one track: a track is at most one blob per camera,
and a match that contradicts cheaper ones is left out.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.stereo.correspondence import PairChoice
from handle_app.core.stereo.rig import RIG_PAIRS


@dataclass(eq=False)
class Track:
    """The blobs of one marker.

    Attributes:
        color: its colour.
        blobs: camera -> blob index in ``CameraDetections.blobs[color]``.
        members: the (pair, match index) of the pairs' matches joined in it.
        kinds: the kinds the members gave it.
    """

    color: str
    blobs: dict[int, int] = field(default_factory=dict)
    members: list[tuple[int, int]] = field(default_factory=list)
    kinds: list[MarkerKind] = field(default_factory=list)


def build_tracks(choices: Mapping[int, PairChoice]) -> list[Track]:
    """The tracks of the pairs' matches (module doc), ordered by their first member
    (pair by pair, match by match), each track's members in that order too."""
    edges = sorted(
        (float(cost), pair, k)
        for pair, choice in choices.items()
        for k, cost in enumerate(choice.costs.tolist())
    )
    track_of: dict[tuple[int, str, int], Track] = {}  # (camera, colour, blob) -> its track
    for _, pair, k in edges:
        color, kind, left_blob, right_blob = choices[pair].found[k]
        left_camera, right_camera = RIG_PAIRS[pair]
        left_node, right_node = (left_camera, color, left_blob), (right_camera, color, right_blob)
        a, b = track_of.get(left_node), track_of.get(right_node)
        if a is None and b is None:
            track = Track(color, {left_camera: left_blob, right_camera: right_blob}, [(pair, k)], [kind])
            track_of[left_node] = track_of[right_node] = track
            continue
        if a is not None and b is not None:
            if a is b:  # both blobs are in it already: a confirming match
                a.members.append((pair, k))
                a.kinds.append(kind)
                continue
            if any(camera in b.blobs and b.blobs[camera] != blob for camera, blob in a.blobs.items()):
                continue  # joining them would give a camera two blobs
            a.blobs.update(b.blobs)
            a.members.extend(b.members)
            a.kinds.extend(b.kinds)
            for camera, blob in b.blobs.items():
                track_of[(camera, color, blob)] = a
            a.members.append((pair, k))
            a.kinds.append(kind)
            continue
        if a is not None:
            grown, camera, blob, node = a, right_camera, right_blob, right_node
        else:
            assert b is not None
            grown, camera, blob, node = b, left_camera, left_blob, left_node
        if camera in grown.blobs:  # that camera has another blob in the track
            continue
        grown.blobs[camera] = blob
        grown.members.append((pair, k))
        grown.kinds.append(kind)
        track_of[node] = grown
    tracks = list({id(t): t for t in track_of.values()}.values())
    for track in tracks:
        if len(track.members) > 1:  # members are distinct: their kinds are never compared
            ordered = sorted(zip(track.members, track.kinds, strict=True))
            track.members = [member for member, _ in ordered]
            track.kinds = [kind for _, kind in ordered]
    tracks.sort(key=lambda t: t.members[0])
    return tracks
