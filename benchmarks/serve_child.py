"""``armpose serve`` in a child process for the benchmarks (fuzz, soak): start it on
127.0.0.1 with an ephemeral port, read its RSS."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
from pathlib import Path


def start_server(flags: list[str], tree: str | None = None) -> tuple[subprocess.Popen, int]:
    """``armpose serve --port 0 *flags`` (of the checkout ``tree``: default the installed
    one), its log at ERROR and drained in a thread; (process, port)."""
    env = dict(os.environ, ARMPOSE_LOG_LEVEL="ERROR")
    if tree:
        env["PYTHONPATH"] = f"{tree}/server:{tree}/client"
    proc = subprocess.Popen([sys.executable, "-m", "armpose.cli", "serve", "--port", "0", *flags], env=env,
                            stderr=subprocess.PIPE, text=True)
    while True:
        line = proc.stderr.readline()
        if not line:
            raise RuntimeError("the server did not start")
        if m := re.search(r"listening on [\d.]+:(\d+)", line):
            threading.Thread(target=lambda: [None for _ in proc.stderr], daemon=True).start()
            return proc, int(m.group(1))


def rss_mb(pid: int) -> float:
    """Resident set size of process ``pid`` [MB]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")
