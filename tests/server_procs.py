"""Start `armpose serve` child processes on 127.0.0.1, port 0, and read their ports from the log."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
from dataclasses import dataclass, field

_LISTENING = re.compile(r"listening on 127\.0\.0\.1:(\d+)")


@dataclass
class ServerProc:
    """One server process; ``lines`` collects its stderr log (read by a thread)."""

    proc: subprocess.Popen
    port: int
    lines: list[str] = field(default_factory=list)

    @property
    def target(self) -> str:
        return f"127.0.0.1:{self.port}"

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(10)


def start_server(*args: str, workers: int = 2, timeout_s: float = 60.0) -> ServerProc:
    """``python -m armpose.cli serve --host 127.0.0.1 --port 0 ARGS``; returns once it listens."""
    env = dict(os.environ, ARMPOSE_WORKERS=str(workers), ARMPOSE_LOG_LEVEL="INFO")
    proc = subprocess.Popen([sys.executable, "-m", "armpose.cli", "serve", "--host", "127.0.0.1", "--port", "0",
                             *args], env=env, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    lines: list[str] = []
    found = threading.Event()
    port: list[int] = []

    def pump() -> None:
        for line in proc.stderr:  # type: ignore[union-attr]
            lines.append(line)
            if not port and (m := _LISTENING.search(line)):
                port.append(int(m.group(1)))
                found.set()
        found.set()

    threading.Thread(target=pump, daemon=True).start()
    if not found.wait(timeout_s) or not port:
        proc.kill()
        raise RuntimeError(f"armpose serve did not report its port: {''.join(lines[-20:])}")
    return ServerProc(proc, port[0], lines)
