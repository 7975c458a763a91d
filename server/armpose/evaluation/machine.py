"""What the numbers ran on: CPU, cores, versions, date."""

from __future__ import annotations

import datetime as _dt
import os
import platform

import numpy as np


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo (or the platform's guess)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_description() -> dict[str, str]:
    """Machine and software facts for the results page."""
    import pinocchio

    return {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": cpu_model(),
        "nproc": str(os.cpu_count()),
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pinocchio.__version__,
    }


def machine_markdown() -> str:
    """One markdown line stating the machine and the date."""
    m = machine_description()
    return (f"Generated {m['date']} on {m['cpu']} ({m['nproc']} cores), {m['os']}, "
            f"Python {m['python']}, numpy {m['numpy']}, Pinocchio {m['pinocchio']}.")
