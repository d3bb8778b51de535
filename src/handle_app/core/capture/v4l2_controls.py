"""V4L2 controls by id: stable names, menus, the flags that say a control cannot be used.

Drivers name their controls as they like and uvcvideo has renamed standard ones
across kernels ("Exposure (Absolute)" became "Exposure Time, Absolute"), so a control
is known by its id (``V4L2_CID_*``); its name here is the kernel's current name of
that id in linuxpy's config form (``V4L2_CID_AUTOGAIN`` -> ``gain_automatic``), and
the driver's own name and the id's constant name (``autogain``) are accepted too.
``VIDIOC_QUERY_EXT_CTRL`` flags (V4L2 spec, "ioctl VIDIOC_QUERYCTRL"): a ``DISABLED``
control is left out, a ``READ_ONLY`` one is never set, an ``INACTIVE`` one is shown
as such (it has no effect now). A menu's items come from ``VIDIOC_QUERYMENU``, which
fails with EINVAL for the indices a driver skips.
"""

from __future__ import annotations

import contextlib
import errno
from dataclasses import dataclass

from linuxpy.video import device as lpd

from handle_app.core.capture.source import ControlInfo, ControlKind

CID = lpd.ControlID
STANDARD_NAMES = {
    int(CID.BRIGHTNESS): "brightness",
    int(CID.CONTRAST): "contrast",
    int(CID.SATURATION): "saturation",
    int(CID.HUE): "hue",
    int(CID.AUTO_WHITE_BALANCE): "white_balance_automatic",
    int(CID.RED_BALANCE): "red_balance",
    int(CID.BLUE_BALANCE): "blue_balance",
    int(CID.GAMMA): "gamma",
    int(CID.EXPOSURE): "exposure",
    int(CID.AUTOGAIN): "gain_automatic",
    int(CID.GAIN): "gain",
    int(CID.HFLIP): "horizontal_flip",
    int(CID.VFLIP): "vertical_flip",
    int(CID.POWER_LINE_FREQUENCY): "power_line_frequency",
    int(CID.WHITE_BALANCE_TEMPERATURE): "white_balance_temperature",
    int(CID.SHARPNESS): "sharpness",
    int(CID.BACKLIGHT_COMPENSATION): "backlight_compensation",
    int(CID.EXPOSURE_AUTO): "auto_exposure",
    int(CID.EXPOSURE_ABSOLUTE): "exposure_time_absolute",
    int(CID.EXPOSURE_AUTO_PRIORITY): "exposure_dynamic_framerate",
}
"""Standard control ids and their names (the kernel's names in v4l2-ctrls-defs.c)."""

MANUAL_EXPOSURE = int(lpd.raw.ExposureAutoType.MANUAL)
SHUTTER_PRIORITY = int(lpd.raw.ExposureAutoType.SHUTTER_PRIORITY)
_KINDS = {
    int(lpd.ControlType.INTEGER): ControlKind.INTEGER,
    int(lpd.ControlType.BOOLEAN): ControlKind.BOOLEAN,
    int(lpd.ControlType.MENU): ControlKind.MENU,
}
_SKIPPED_TYPES = {int(lpd.ControlType.CTRL_CLASS), int(lpd.ControlType.BUTTON)}


def control_name(label: str) -> str:
    """linuxpy's config name of a control: ``Gain, Automatic`` -> ``gain_automatic``."""
    name = label.lower().replace("(", "").replace(")", "")
    return name.replace(", ", "_").replace(" ", "_")


@dataclass
class V4L2Control:
    """One control as ``VIDIOC_QUERY_EXT_CTRL`` describes it.

    Attributes:
        menu: for a menu control, the item indices the driver offers -> their names.
    """

    id: int
    name: str
    label: str
    type: int
    minimum: int
    maximum: int
    step: int
    default: int
    flags: int
    menu: dict[int, str] | None = None

    @property
    def read_only(self) -> bool:
        """It cannot be set (``V4L2_CTRL_FLAG_READ_ONLY``)."""
        return bool(self.flags & lpd.ControlFlag.READ_ONLY)

    @property
    def inactive(self) -> bool:
        """It has no effect now (``V4L2_CTRL_FLAG_INACTIVE``)."""
        return bool(self.flags & lpd.ControlFlag.INACTIVE)

    @property
    def aliases(self) -> set[str]:
        """Names it is also found by: the driver's label and the id's constant name."""
        names = {self.name, control_name(self.label)}
        with contextlib.suppress(ValueError):  # not a standard id
            names.add(CID(self.id).name.lower())
        return names

    def info(self, value: int) -> ControlInfo:
        """Its :class:`ControlInfo` with ``value``."""
        return ControlInfo(
            name=self.name,
            label=self.label,
            kind=_KINDS.get(self.type, ControlKind.OTHER),
            minimum=self.minimum,
            maximum=self.maximum,
            step=self.step,
            default=self.default,
            value=value,
            id=self.id,
            inactive=self.inactive,
            read_only=self.read_only,
        )


def _menu_items(fd: int, control: lpd.raw.v4l2_query_ext_ctrl) -> dict[int, str]:
    items: dict[int, str] = {}
    query = lpd.raw.v4l2_querymenu()
    for index in range(int(control.minimum), int(control.maximum) + 1):
        query.id, query.index = control.id, index
        try:
            lpd.ioctl(fd, lpd.IOC.QUERYMENU, query)
        except OSError as error:
            if error.errno == errno.EINVAL:  # an index the driver skips
                continue
            raise
        items[index] = query.m1.name.decode(errors="replace")
    return items


def read_controls(fd: int) -> dict[str, V4L2Control]:
    """Every usable control of the device by name (disabled ones, classes and buttons left out)."""
    controls: dict[str, V4L2Control] = {}
    for raw in lpd.iter_read_controls(fd):
        if int(raw.type) in _SKIPPED_TYPES or raw.flags & lpd.ControlFlag.DISABLED:
            continue
        label = raw.name.decode(errors="replace")
        control = V4L2Control(
            id=int(raw.id),
            name=STANDARD_NAMES.get(int(raw.id), control_name(label)),
            label=label,
            type=int(raw.type),
            minimum=int(raw.minimum),
            maximum=int(raw.maximum),
            step=max(int(raw.step), 1),
            default=int(raw.default_value),
            flags=int(raw.flags),
        )
        if control.type == int(lpd.ControlType.MENU):
            control.menu = _menu_items(fd, raw)
        controls[control.name] = control
    return controls


def find_control(controls: dict[str, V4L2Control], name: str) -> V4L2Control | None:
    """The control called ``name`` (its stable name, the driver's, or the id's)."""
    key = control_name(name)
    if key in controls:
        return controls[key]
    return next((c for c in controls.values() if key in c.aliases), None)


def value_problem(control: V4L2Control, value: int) -> str | None:
    """Why ``value`` cannot be set on ``control``, None if it can."""
    if control.read_only:
        return f"{control.name} is read-only"
    if not control.minimum <= value <= control.maximum:
        return f"{control.name} must be {control.minimum}-{control.maximum}, not {value}"
    if control.menu is not None and value not in control.menu:
        offered = ", ".join(f"{i} ({n})" for i, n in sorted(control.menu.items()))
        return f"{control.name} offers {offered}, not {value}"
    if (value - control.minimum) % control.step:
        return f"{control.name} goes in steps of {control.step} from {control.minimum}; {value} is not one"
    return None


def manual_settings(controls: dict[str, V4L2Control]) -> tuple[dict[int, int], list[str]]:
    """The values that turn automatic gain, white balance and exposure off; and warnings.

    A menu of automatic exposure without MANUAL (many UVC cameras offer only
    aperture priority) gets shutter priority if it has that (the exposure time is
    then manual), else it is left as it is, with a warning.
    """
    by_id = {c.id: c for c in controls.values()}
    settings: dict[int, int] = {}
    warnings: list[str] = []
    for control_id in (int(CID.AUTOGAIN), int(CID.AUTO_WHITE_BALANCE)):
        control = by_id.get(control_id)
        if control is not None and not control.read_only:
            settings[control_id] = 0
    exposure = by_id.get(int(CID.EXPOSURE_AUTO))
    if exposure is not None and not exposure.read_only:
        menu = exposure.menu or {}
        if MANUAL_EXPOSURE in menu or not menu:
            settings[exposure.id] = MANUAL_EXPOSURE
        elif SHUTTER_PRIORITY in menu:
            settings[exposure.id] = SHUTTER_PRIORITY
            warnings.append(
                "auto_exposure has no manual mode; shutter priority is used (exposure time manual)"
            )
        else:
            offered = ", ".join(menu.values())
            warnings.append(
                f"auto_exposure has no manual mode (it offers {offered}); exposure stays automatic"
            )
    return settings, warnings
