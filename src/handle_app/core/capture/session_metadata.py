"""What a session stores about its cameras beyond the contract: identity, applied controls.

root.xml's ``<camera>`` gets two optional elements (readers of the contract ignore
elements they do not know; ``/work/shared/session-format.md`` names none for this)::

    <camera id="1" ...>
      <device>/dev/video2</device> ... <fps>60</fps>
      <device_identity by_path="/dev/v4l/by-path/pci-0000:00:14.0-usb-0:1:1.0-video-index0"
                       bus="usb-0000:00:14.0-1" driver="ov534"/>
      <applied_controls>
        <control id="0x00980913" name="gain" value="20"/>
      </applied_controls>
    </camera>

``device`` keeps its meaning (the device the frames were read from); the by-path name
is the one that finds the same physical camera again after a reboot.
"""

from __future__ import annotations

from collections.abc import Mapping

from lxml import etree

from handle_app.core.capture.source import ControlInfo, SourceInfo
from handle_app.core.errors import CaptureError
from handle_app.core.session.xmlio import XmlExtras

IDENTITY = "device_identity"
CONTROLS = "applied_controls"


def camera_extras(info: SourceInfo, controls: Mapping[str, ControlInfo]) -> XmlExtras:
    """The optional ``<device_identity>`` and ``<applied_controls>`` of one camera."""
    children: list[bytes] = []
    identity = {"by_path": info.stable_name, "bus": info.bus, "driver": info.driver}
    identity = {k: v for k, v in identity.items() if v}
    if identity:
        children.append(etree.tostring(etree.Element(IDENTITY, identity)))
    if controls:
        node = etree.Element(CONTROLS)
        for name, control in sorted(controls.items()):
            attributes = {"name": name, "value": str(control.value)}
            if control.id:
                attributes = {"id": f"0x{control.id:08x}", **attributes}
            etree.SubElement(node, "control", attributes)
        children.append(etree.tostring(node))
    return XmlExtras(children=tuple(children))


def applied_controls(extras: XmlExtras) -> dict[str, int]:
    """The controls an ``<applied_controls>`` of ``extras`` lists: name -> value."""
    for child in extras.children:
        node = etree.fromstring(child)
        if node.tag == CONTROLS:
            return {c.get("name", ""): int(c.get("value", "0")) for c in node.iter("control")}
    return {}


def check_granted_rates(infos: Mapping[int, SourceInfo], fps: float, tolerance: float) -> None:
    """Refuse cameras whose driver granted another rate than ``fps``.

    Raises:
        CaptureError: naming each such camera, what it grants and what to do.
    """
    wrong = [
        f"camera {c} ({info.device}) runs at {info.fps:g} fps"
        for c, info in sorted(infos.items())
        if abs(info.fps / fps - 1.0) > tolerance
    ]
    if wrong:
        raise CaptureError(
            f"{'; '.join(wrong)}, not the {fps:g} fps asked: its driver does not grant that rate for "
            "YUYV 640x480, so its frames would not match the others'; use a camera that does "
            "(handle-app record --list shows the rates each one offers)"
        )
