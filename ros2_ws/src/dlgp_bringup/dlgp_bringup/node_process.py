"""A node of the stack as a subprocess, for tests, benchmarks and launchers on a pip-only machine.

``python -m MODULE --ros-args ...`` with its own ``ROS_DOMAIN_ID``, output to a log file, stopped
with SIGINT (then killed if it does not exit). No ROS import: the child process is the ROS node.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path


def params(**values: object) -> list[str]:
    """``-p key:=value`` arguments of ``--ros-args``."""
    out: list[str] = []
    for key, value in values.items():
        out += ["-p", f"{key}:={value}"]
    return out


class NodeProcess:
    """``python -m MODULE --ros-args ARGS`` in ROS domain ``domain``, its output in ``log``.

    ``command`` (an executable and its first arguments, e.g. the console script ``sim_node``) replaces
    ``python -m MODULE``; ``new_session`` starts the node in its own session, so that a Ctrl-C in the
    launcher's terminal reaches only the launcher, which then stops the nodes in its own order."""

    def __init__(
        self,
        module: str,
        domain: int,
        log: Path,
        args: list[str],
        *,
        command: list[str] | None = None,
        new_session: bool = False,
    ) -> None:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
        self.log = log
        self._file = log.open("w")
        start = command if command is not None else [sys.executable, "-m", module]
        self.process = subprocess.Popen(
            [*start, "--ros-args", *args],
            env=env,
            stdout=self._file,
            stderr=subprocess.STDOUT,
            start_new_session=new_session,
        )

    def alive(self) -> bool:
        return self.process.poll() is None

    def output(self) -> str:
        """Everything the node printed so far."""
        if not self._file.closed:
            self._file.flush()
        return self.log.read_text()

    def stop(self, timeout: float = 20.0) -> int:
        """SIGINT, wait up to ``timeout`` s, kill if needed; returns the exit status."""
        if self.alive():
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if not self._file.closed:
            self._file.close()
        return int(self.process.returncode)
