"""The tools of a Crazyflie firmware build and the firmware's kbuild configuration step.

:mod:`rpfc.crazyflie.firmware` builds the extension; this module finds the tools (swig, gcc,
make, flex, bison, the Python headers: :data:`DEBIAN_PACKAGES`), runs them with a clear
error, and writes the firmware's configuration header (``autoconf.h``) from one of its
``configs/*_defconfig`` and optional kbuild lines, in a writable copy of the checkout.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sysconfig
from collections.abc import Sequence
from pathlib import Path

from rpfc.errors import EnvironmentFailureError, ScenarioError

__all__ = [
    "DEBIAN_PACKAGES",
    "FirmwareToolError",
    "check_config",
    "generate_autoconf",
    "missing_tools",
    "python_include",
    "require_tools",
    "run",
    "tool_version",
]

#: Debian packages that provide the tools of a build.
DEBIAN_PACKAGES = ("swig", "gcc", "make", "flex", "bison", "python3-dev")


class FirmwareToolError(EnvironmentFailureError):
    """A tool of the build (swig, gcc, make, flex, bison, the Python headers) is missing or
    failed; the message names it and the Debian packages to install."""


def python_include() -> Path:
    """The folder of this interpreter's ``Python.h`` (its own headers, not the system's)."""
    return Path(sysconfig.get_paths()["include"])


def missing_tools() -> list[str]:
    """The tools of a build that cannot be found (``[]`` if all are there).

    Examples
    --------
    >>> isinstance(missing_tools(), list)
    True
    """
    missing = [t for t in ("swig", "gcc", "make", "flex", "bison") if shutil.which(t) is None]
    if not (python_include() / "Python.h").is_file():
        missing.append(f"Python.h (looked in {python_include()})")
    return missing


def require_tools() -> None:
    """Raise :class:`FirmwareToolError` naming the missing tools and the Debian packages."""
    missing = missing_tools()
    if missing:
        raise FirmwareToolError(
            f"building the Crazyflie firmware extension needs {', '.join(missing)}; "
            f"install the Debian packages: apt-get install {' '.join(DEBIAN_PACKAGES)}"
        )


def tool_version(cmd: Sequence[str]) -> str:
    """What ``cmd`` (e.g. ``swig -version``) prints, or ``""`` if it cannot run."""
    try:
        proc = subprocess.run(list(cmd), capture_output=True, text=True, timeout=30)
    except OSError:
        return ""
    return (proc.stdout + proc.stderr).strip()


def run(cmd: Sequence[str], cwd: Path, what: str, timeout: float = 300.0) -> None:
    """Run a build step in ``cwd``; on failure raise :class:`FirmwareToolError` with ``what``
    and the last lines of its output. ``make``'s variables of a calling make are dropped."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "KBUILD_OUTPUT")}
    try:
        proc = subprocess.run(
            list(cmd), cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env
        )
    except subprocess.TimeoutExpired as exc:
        raise FirmwareToolError(f"{what} took more than {timeout:g} s: {' '.join(cmd)}") from exc
    except OSError as exc:
        raise FirmwareToolError(
            f"{what} could not run {cmd[0]} ({exc.strerror}); install the Debian packages: "
            f"apt-get install {' '.join(DEBIAN_PACKAGES)}"
        ) from exc
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        raise FirmwareToolError(f"{what} failed ({' '.join(cmd)}):\n{tail}")


_OPTION = re.compile(r"^(CONFIG_(\w+)=(\S+)|# CONFIG_(\w+) is not set)$")


def check_config(root: Path, defconfig: str, options: Sequence[str]) -> None:
    """Refuse (:class:`~rpfc.errors.ScenarioError`) a ``defconfig`` that is not one of the
    checkout's ``configs/*_defconfig`` or an option that is not a kbuild line."""
    if (
        not re.fullmatch(r"[\w.-]+_defconfig", defconfig)
        or not (root / "configs" / defconfig).is_file()
    ):
        known = sorted(p.name for p in (root / "configs").glob("*_defconfig"))
        raise ScenarioError(
            f"defconfig {defconfig!r} is not a configuration of the firmware checkout {root}; "
            f"one of {', '.join(known)}"
        )
    for line in options:
        if not isinstance(line, str) or not _OPTION.match(line):
            raise ScenarioError(
                f"firmware option {line!r} is not a kbuild line ('CONFIG_NAME=value' or "
                f"'# CONFIG_NAME is not set')"
            )


def _set_options(config: Path, options: Sequence[str]) -> None:
    """Replace the lines of ``options``' symbols in ``.config``; the new lines go last (the
    last line of a Kconfig choice wins)."""
    names = set()
    for line in options:
        m = _OPTION.match(line)  # every line matches (checked by check_config)
        if m is not None:
            names.add(m.group(2) or m.group(4))
    kept = [
        line
        for line in config.read_text().splitlines()
        if not any(re.match(rf"^(# )?CONFIG_{n}[= ]", line) for n in names)
    ]
    config.write_text("\n".join([*kept, *options]) + "\n")


def _check_options(header: Path, options: Sequence[str]) -> None:
    text = header.read_text()
    for line in options:
        m = _OPTION.match(line)
        if m is not None and m.group(3) == "y" and f"#define CONFIG_{m.group(2)} 1" not in text:
            raise ScenarioError(
                f"the firmware's Kconfig did not accept {line!r} (a dependency is missing, "
                f"or the symbol does not exist in this firmware version)"
            )


def generate_autoconf(
    root: Path, scratch: Path, generated: Path, defconfig: str, options: Sequence[str]
) -> None:
    """``make <defconfig> && make silentoldconfig`` in a writable copy of the tree, with
    ``options`` written into ``.config`` between the two; the resulting ``autoconf.h`` is
    copied to ``generated``."""
    copy = scratch / "firmware"
    shutil.copytree(root, copy, ignore=shutil.ignore_patterns(".git", "build"), symlinks=True)
    for dirpath, _, filenames in os.walk(copy):  # a read-only checkout copies read-only
        os.chmod(dirpath, 0o755)
        for f in filenames:
            p = Path(dirpath) / f
            if not p.is_symlink():
                os.chmod(p, os.stat(p).st_mode | 0o200)
    run(["make", defconfig], copy, f"the firmware's kbuild (make {defconfig})")
    if options:
        _set_options(copy / "build" / ".config", options)
    run(["make", "silentoldconfig"], copy, "the firmware's kbuild (make silentoldconfig)")
    header = copy / "build" / "include" / "generated" / "autoconf.h"
    if not header.is_file():
        raise FirmwareToolError(f"the firmware's kbuild wrote no {header.relative_to(copy)}")
    _check_options(header, options)
    generated.mkdir(parents=True, exist_ok=True)
    shutil.copy2(header, generated / "autoconf.h")
