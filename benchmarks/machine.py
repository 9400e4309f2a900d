"""What a benchmark ran on: one line for the docs, and the load on the machine.

The machine is shared and noisy, so every benchmark page states the CPU, the
package versions and the 1-minute load average at the start and end of its run.
"""
from __future__ import annotations

import importlib.metadata as metadata
import os
import platform
from pathlib import Path


def package_version(name: str) -> str:
    """Installed version of a distribution, or ``"not installed"``."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "not installed"


def cpu_name() -> str:
    """The CPU's model name from /proc/cpuinfo (falls back to ``platform``)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def describe(*packages: str) -> str:
    """``"<CPU>, nproc = N, Python X, numpy Y, <package> <version>, ..."``."""
    import numpy as np

    versions = "".join(f", {name} {package_version(name)}" for name in packages)
    return (f"{cpu_name()}, nproc = {os.cpu_count()}, Python {platform.python_version()}, "
            f"numpy {np.__version__}{versions}")


def loadavg() -> str:
    """The 1-minute load average as text (``"?"`` where /proc is not there)."""
    try:
        return Path("/proc/loadavg").read_text().split()[0]
    except OSError:
        return "?"
